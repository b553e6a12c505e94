// The defocus-aware reference (issue 10, item 7): what an eye focused at remapped depth d'_f
// sees of the scene through the reconstruction's pupil, by geometric optics in hologram space.
//
// The pinhole reference is sharp everywhere, so a reconstruction that defocuses correctly is
// scored as wrong wherever the scene is not on the focus plane. In hologram space a point of
// pixel (i, j) sits at the pinhole's lateral position and at depth d' (Eq. 4, RemapDepth); its
// light leaves it within the cone of its disk, tan(alpha) <= r tan(theta_k) (Eq. 5, the WRP
// offset rho <= rho_max = r d' tan(theta_k) is the direction rho / d'), and the eye's pupil
// (reconstruct's Pupil: centre (cx, cy) and radius in units of the band, sin = u lambda / (2p))
// passes the directions inside it. A ray of direction (sx, sy) (direction sines) crosses the
// focus plane (d' - d'_f) (tx, ty) to the side, t = s / sqrt(1 - |s|^2): the blur of a point is
// the aperture (pupil and cone) scaled by |d' - d'_f|, its centre shifted by the parallax of the
// pupil's centre (as OffAxisReference, for which this is the limit of a small pupil).
//
// Method: accumulation-buffer depth of field (Haeberli and Akeley 1990) on the pinhole's layered
// depth image (front surface and kPinholeLayers - 1 behind it along each pixel's ray). For each
// of N directions spread evenly over the aperture (a Vogel spiral), every layer's pixel is moved
// by its parallax (d' - d'_f) t / p and the nearest surface (smallest d') wins each target pixel:
// the view along that direction with its occlusion right (a blurred background cannot cover an
// in-focus occluder; a blurred occluder uncovers the surface behind it from the deeper layers).
// The N views are averaged. A moved pixel covers the target centres inside its footprint, the
// rectangle between the midpoints to its moved neighbours on the same surface (neighbours whose
// parallax differs by under half a pixel), or its own unit square at a depth edge, so a slanted
// surface leaves no holes along its rows and columns (two rows' rectangles are sheared by their
// parallax difference, a small fraction of a pixel). Channels differ: theta_k and therefore the
// blur grow with lambda.
//
// Limits: geometric optics only (no diffraction: the pupil's own blur of about 1 / radius pixels
// and the speckle are not in the reference); surfaces that none of the layers holds (hidden
// behind more than kPinholeLayers - 1 others) cannot be uncovered, and target pixels that no
// moved pixel covers in some views (the image border) average over the views that cover them;
// the disks' energy is taken as uniform over the aperture (the constant-amplitude disk; the
// 1/R option tilts it slightly).
#pragma once

#include <array>

#include "holo/core/options.h"
#include "holo/eval/reference.h"
#include "holo/propagate/asm.h"
#include "holo/reconstruct/reconstruct.h"

namespace holo {

struct DefocusView {
    double focusDepth = 0.0;       // d'_f, metres (hologram space, as RemapDepth)
    const Pupil* pupil = nullptr;  // none: the whole band
    double radiusScale = 1.0;      // the disks' r (the cone of light each point sends)
    // Directions at most. N is about one per pixel of the largest blur disk, pi R^2; beyond
    // R = sqrt(maxSamples / pi) (12.8 pixels) the most defocused points blur to a pattern of
    // dots sqrt(pi R^2 / maxSamples) pixels apart instead of a filled disk.
    int maxSamples = 512;
};

struct DefocusImage {
    RgbPlanes image;                                // linear, the pinhole reference's scale
    std::array<int, kChannels> samples{};           // directions averaged, per channel
    std::array<double, kChannels> maxBlurPixels{};  // the largest blur radius, pixels
};

// The view of `reference` (rendered with `options`' SLM and depth range) through `view`.
// With every pixel on the focus plane (or a pupil too small to move any pixel by half a pixel)
// it is the pinhole image exactly.
DefocusImage RenderDefocusReference(const PinholeReference& reference, const RunOptions& options,
                                    const DefocusView& view);

}  // namespace holo
