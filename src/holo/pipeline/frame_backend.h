// The seam between the frame renderer and where its per-pixel stages run (render.backend,
// docs/gpu.md): the CPU and Vulkan frames run the same sequence of stages, splat ->
// propagate -> encode, through this one small interface. The frame renderer times each call
// (host wall time); a GPU backend adds its device time per stage (gpu_splat, ...).
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "holo/core/options.h"
#include "holo/core/points.h"
#include "holo/encode/lut.h"
#include "holo/pipeline/hologram.h"
#include "holo/pipeline/recording_planes.h"
#include "holo/util/stats.h"

namespace holo {

// The device's copy of the next Splat's points (SplatInput): which projection left them
// (FramePoints::deviceCopy), whether the host's amplitudes carry the visibility weights the
// device's do not, and, where the host has none of them (SplatInput::download), how many there
// are and whether their occlusion masks are on the device too.
struct DevicePoints {
    uint64_t copy = 0;
    bool visibilityWeighted = false;
    std::size_t deviceOnly = 0;  // > 0: the Splat's host arrays are empty
    bool masks = false;          // with deviceOnly: the masks are on the device (render.occlusion)
};

class FrameBackend {
  public:
    virtual ~FrameBackend() = default;
    // The three channels' WRPs, cleared, with every point added to its channel's (paper
    // Eq. 6), occluded segments dropped. segmentMasks: per point, or nullptr (all visible).
    virtual void Splat(const HologramPoints& points, const uint16_t* segmentMasks, KernelStats& kernel) = 0;
    // The next Splat's points (and masks, when it has them) are also those the device
    // projection points.copy left on its device (SplatInput::deviceCopy): a backend on that
    // device may read them there instead of the host's arrays. points.visibilityWeighted: the
    // host's amplitudes are the device's times VisibilityWeight of the point's mask, which a
    // backend reading the device's points then applies itself. With points.deviceOnly the next
    // Splat's points and masks are empty and null on the host (only after TakesDevicePoints
    // said yes). The default ignores it all.
    virtual void UseDevicePoints(const DevicePoints& points) {}
    // Whether the next Splat can read `points` on the device with nothing of them on the host
    // (the backend prepares there and the device still holds that copy). The default: no, the
    // frame renderer downloads them first (SplatInput::download).
    virtual bool TakesDevicePoints(const DevicePoints& points) { return false; }
    // Whether TakesDevicePoints may ever say yes (the backend prepares the splat on the device);
    // where not, every frame's points come to the host. The default: no.
    virtual bool ReadsDevicePoints() const { return false; }
    // Each WRP propagated by -z_w to the SLM plane (band-limited ASM, DESIGN.md "Propagation").
    virtual void Propagate() = 0;
    // Starts the frame's remaining work where it runs asynchronously (a GPU backend records
    // the encoding and read-back and submits the frame), so that the caller can compute the
    // next frame's points meanwhile; Encode() then waits for it. `fields`: Encode will be
    // asked for the fields. The default does nothing: Encode does all of it.
    virtual void Submit(bool fields) {}
    // The SLM windows encoded to 8-bit levels (W x H per channel); the complex SLM fields too
    // when `fields` is given. Adds the backend's own figures (device times) to stats.
    virtual void Encode(std::array<std::vector<uint8_t>, kChannels>& levels,
                        std::array<ComplexPlane, kChannels>* fields, Stats& stats) = 0;
    // The energy each channel's WRP received in the last Splat (FrameResult::energy, the colour
    // balance of DESIGN.md "Colour and amplitude"). The CPU backend sums |U|^2 over its planes;
    // the default is EstimateWrpEnergy's incoherent sum over the points.
    virtual std::array<double, kChannels> WrpEnergy(const HologramPoints& points, const uint16_t* segmentMasks,
                                                    const RunOptions& options);
    // Where WrpEnergy cannot know it yet (a GPU backend that reads it back with the frame: the
    // Vulkan backend's joined preparation), the last Splat's energy once Encode returned; the
    // default: none, WrpEnergy's stands.
    virtual std::optional<std::array<double, kChannels>> EncodedWrpEnergy() { return std::nullopt; }
    // The recording planes the next frames use (hologram.wrp, recording_planes.h), chosen by
    // the frame renderer from the first frame's points (before the first Splat).
    virtual void UsePlanes(const RecordingPlanes& planes) = 0;
    // Progressive accumulation (FrameRenderer::Accumulate, the API's refine), between Splat and
    // Propagate: the planes just splatted are added to the backend's running sum (`first`: the
    // sum starts with them) and the planes become that sum, so that what propagates is every
    // batch so far (the planes are linear in the points).
    virtual void Accumulate(bool first) = 0;
    // Whether the backend's device works while the host does (a GPU; not the CPU backend, nor a
    // device that runs on the host's own cores): FrameRenderer::RenderSequence then starts the
    // next frame before it hands the current one over. The default: no.
    virtual bool DeviceBesideHost() const { return false; }
    // Said before a Splat that Accumulate will follow (a backend that might record the frame
    // twice records it once). The default ignores it.
    virtual void NextSplatAccumulates() {}
};

// Per channel, the sum over its points of each disk's energy: a^2 under hologram.amplitude =
// "energy" (a^2 N pi rho_max^2 / p^2 pixels, over R^2 with 1/R, under "paper"), times the
// share of its 16 segments left visible. The expected WRP energy (random phases make the cross
// terms average out), without the plane's edges; within about 1% of PlaneEnergy on the demo.
// Summed as a device sums it (the splat's preparation, docs/gpu.md): each block of
// kWrpEnergyBlock points in point order (PointWrpEnergy, assign_math.h), then the blocks' sums
// as SumWrpEnergyBlocks sums them, so that the host and the device give the same bits.
std::array<double, kChannels> EstimateWrpEnergy(const HologramPoints& points, const uint16_t* segmentMasks,
                                                const RunOptions& options);
inline constexpr std::size_t kWrpEnergyBlock = 64;
inline constexpr std::size_t kWrpEnergyChunk = 1024;  // blocks
// Blocks' energies, kChannels doubles a block (block b's channel c at blocks[b kChannels + c]),
// summed per channel: each chunk of kWrpEnergyChunk blocks in block order, then the chunks' sums
// in chunk order (the host sums its chunks in parallel).
std::array<double, kChannels> SumWrpEnergyBlocks(const double* blocks, std::size_t count);

// The backend that options.render.backend names. Throws InputError naming render.backend when
// it cannot run here (a build without HOLO_VULKAN, no Vulkan device).
std::unique_ptr<FrameBackend> MakeFrameBackend(const RunOptions& options, const WrpLayout& layout,
                                               const std::array<Lut, kChannels>& luts);

std::unique_ptr<FrameBackend> MakeCpuFrameBackend(const RunOptions& options, const WrpLayout& layout,
                                                  const std::array<Lut, kChannels>& luts);

// Why render.backend = "vulkan" cannot run here ("" when it can): no HOLO_VULKAN build, no
// loader, no usable device. Makes the shared Vulkan device on first use.
std::string VulkanProblem();
// Why render.splat = "mesh" cannot run here ("" when it can): VulkanProblem(), or a device
// without VK_EXT_mesh_shader or a feature that path needs (docs/gpu.md "The mesh path").
std::string VulkanMeshProblem();
// Why the Vulkan splat cannot prepare its disks on the device ("" when it can: docs/gpu.md
// "Preparation on the device"): VulkanProblem(), or a device without 64-bit integers.
std::string VulkanDevicePrepareProblem();
// Whether the Vulkan device runs on the host's own cores (lavapipe); false without one.
bool VulkanDeviceIsCpu();

#if HOLO_HAVE_VULKAN
// gpu/vulkan_frame.cpp.
std::unique_ptr<FrameBackend> MakeVulkanFrameBackend(const RunOptions& options, const WrpLayout& layout,
                                                     const std::array<Lut, kChannels>& luts);
#endif

}  // namespace holo
