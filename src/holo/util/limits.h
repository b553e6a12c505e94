// The ranges holo accepts from its inputs, checked once where a number enters (a config key, a
// flag, a file) so that the code after it never sees a value it cannot represent. Each limit
// is documented in docs/robustness.md; change both together.
#pragma once

#include <cstdint>

namespace holo {

// Scene coordinates (vertices, camera, lights) in scene units. Embree's builders and traversal
// assert on bounds near float's range (about 1e19 trips them); 1e8 leaves float's 24-bit
// mantissa a resolution of ~10 units at the edge, far beyond any scene a hologram shows.
inline constexpr double kMaxSceneCoordinate = 1e8;

// Points per frame (render.points, --points): 2^40 keeps every product of the count with a
// per-point size (the memory estimates, buffer sizes) far from int64 overflow; the up-front
// memory check refuses any count this machine cannot hold long before.
inline constexpr int64_t kMaxPointsPerFrame = int64_t(1) << 40;

// One side of an SLM or a WRP grid in pixels: 2^20 keeps width + 2 x guard, FFT sizes and the
// products that index a plane far from int overflow.
inline constexpr int64_t kMaxGridSide = int64_t(1) << 20;
// Pixels of the WRP grid (the SLM grid plus its guard band), so that a plane's element count
// and byte size fit in int64 and an FFT of it can be planned.
inline constexpr int64_t kMaxGridPixels = int64_t(1) << 30;

// A light's radiant intensity (colour x intensity): finite in float once multiplied.
inline constexpr double kMaxLightIntensity = 1e30;

// A compressed image (PNG texture or input PNG) may not declare more decoded bytes than
// deflate's best ratio (1032:1) allows for its file size, plus a page of slack for the chunks.
inline constexpr uint64_t kMaxDeflateRatio = 1032;

// The time one scene import may take in the executable before it is ended with a message
// (scene/import_guard.h; $HOLO_IMPORT_SECONDS overrides): the largest test models import in
// well under a second, a hang is never legitimate.
inline constexpr unsigned kImportSeconds = 300;

}  // namespace holo
