#include "holo/gpu/vulkan_frame.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdlib>
#include <cstring>
#include <string>
#include <utility>
#include <vector>

#include "holo/encode/phase.h"
#include "holo/gpu/gpu_disk.h"
#include "holo/gpu/gpu_rays.h"
#include "holo/gpu/vulkan_run.h"
#include "holo/gpu/vulkan_context.h"
#include "holo/gpu/vulkan_disk_cache.h"
#include "holo/gpu/vulkan_fft.h"
#include "holo/gpu/vulkan_mesh_splat.h"
#include "holo/pipeline/recording_planes.h"
#include "holo/propagate/asm.h"
#include "holo/splat/pointfield.h"
#include "holo/splat/psf.h"
#include "holo/util/error.h"

namespace holo {
namespace {

constexpr int kTile = HOLO_SPLAT_TILE;

// Push-constant blocks, as the shaders declare them.
struct SplatPush {
    int32_t gridWidth, gridHeight, tilesX, tileCount, fastTrig;
    uint32_t planeStride;
    double cot1, cot2, cot3;
};
static_assert(sizeof(SplatPush) == 48);
struct EncodePush {
    int32_t gridWidth;
    uint32_t planeStride;
    int32_t windowX, windowY, width, height;
    uint32_t words;
    float binsPerRadian;
    uint32_t mode;  // encode.comp: 0 phase-only, 1 double-phase's peak, 2 double-phase coding
};
static_assert(sizeof(EncodePush) == 36);
// prepare.comp's workgroups are EstimateWrpEnergy's blocks.
static_assert(HOLO_PREPARE_GROUP == kWrpEnergyBlock);
// One invocation per recording-plane slot counts a workgroup's drawn points (prepare.comp).
static_assert(3 * HOLO_PREPARE_MAX_PLANES <= HOLO_PREPARE_GROUP);

// Timestamps: before the splat, after it, after propagation, after encoding.
// kPrepared: the joined preparation's end (docs/gpu.md "Preparation on the device"); elsewhere
// right after kStart.
enum Timestamp : uint32_t { kStart, kPrepared, kSplatDone, kPropagateDone, kEncodeDone, kTimestamps };

// ForEachDiskTile (psf.h) on the splat's 16 x 16 tiles, as the CPU's tile kernel bins.
template <class Visit>
void ForEachTile(const PreparedDisk& disk, int gridWidth, int gridHeight, int tilesX, Visit&& visit) {
    ForEachDiskTile(disk, gridWidth, gridHeight, kTile, kTile, tilesX, std::forward<Visit>(visit));
}

// The device's writes made visible to the host's reads after the fence.
void BarrierToHost(VkCommandBuffer commands) {
    VkMemoryBarrier toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    toHost.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &toHost, 0, nullptr, 0, nullptr);
}

// Between compute and transfer commands.
void Barrier(VkCommandBuffer commands) {
    const VkPipelineStageFlags stages = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT;
    RecordBarrier(commands, stages, stages);
}

// Push-constant blocks of the propagation's helper shaders.
struct SpectrumSumPush {
    uint32_t count, terms, stride, transferOffset, first;
};
struct EmbedPush {
    int32_t width, height, gridWidth, gridHeight, inX, inY;
    uint32_t sourceOffset, count;
};
struct AccumulatePush {
    uint32_t count, first;
};

// Where the splat's disks are prepared and binned (docs/gpu.md "Preparation on the device"):
// on the device (prepare.comp) where it has 64-bit integers and is a GPU; on the host where it
// runs on the host's own cores (lavapipe: the CPU's vectorised PrepareDisk is faster there) and
// for the mesh splat. HOLO_VULKAN_PREPARE = "gpu" or "host" overrides the choice.
bool PrepareOnDevice(const VulkanContext& context) {
    if (!context.HasInt64()) return false;
    const char* value = std::getenv("HOLO_VULKAN_PREPARE");
    const std::string choice = value ? value : "";
    if (choice == "gpu") return true;
    if (choice == "host") return false;
    if (!choice.empty())
        ThrowInput("HOLO_VULKAN_PREPARE = \"{}\": expected \"gpu\" or \"host\" (or unset: the device on a GPU)", choice);
    return !context.IsCpuDevice();
}

// HOLO_VULKAN_PREPARE_WAIT=1: the device's preparation is its own submission every frame, the
// host waiting for its totals (the bins' size, the colour balance) before it records the splat,
// as before the joined preparation (for comparisons).
bool PrepareWaitForced() { return VulkanSwitchOn("HOLO_VULKAN_PREPARE_WAIT"); }

// HOLO_VULKAN_BIN_CAPACITY=N: a joined frame's tile bins hold at most N indices (however large
// their buffer), so that tests see a frame outgrow them and be recorded again. Unset: no bound.
uint32_t BinCapacityBound() {
    return uint32_t(EnvironmentNumber("HOLO_VULKAN_BIN_CAPACITY", ~0u, 1, ~0u - 1, "a number of bin entries",
                                      fmt::format("from 1 to {}", ~0u - 1)));
}

uint32_t Groups(std::size_t count, uint32_t cap) {
    return std::max<uint32_t>(1, std::min<uint32_t>(uint32_t((count + 255) / 256), cap));
}

class VulkanFrameBackend final : public FrameBackend {
  public:
    VulkanFrameBackend(const RunOptions& options, const WrpLayout& layout, const std::array<Lut, kChannels>& luts)
        : options_(options), wrpLayout_(layout), luts_(luts), context_(VulkanContext::Shared()),
          fftCacheFolder_(VulkanCacheFolder(options.propagate.cacheDir)) {
        for (int c = 0; c < kChannels; ++c) optics_[c] = MakeDiskOptics(FieldSettings(options, c));
        Configure(PaperPlanes());  // until the frame renderer chooses
        if (options.render.splat == SplatPath::Mesh) RequireMeshSplat(context_);
        devicePrepare_ = PrepareOnDevice(context_);
    }

    ~VulkanFrameBackend() override { Destroy(); }

    void UsePlanes(const RecordingPlanes& planes) override {
        if (planes == planes_) return;
        Destroy();
        Configure(planes);
    }

    std::array<double, kChannels> WrpEnergy(const HologramPoints& points, const uint16_t* masks,
                                            const RunOptions& options) override {
        // Prepared on the device: the preparation summed it there, in the host's order; a
        // joined preparation's comes back with the frame (EncodedWrpEnergy).
        if (joined_) return {};
        if (energyOnDevice_) return deviceEnergy_;
        return FrameBackend::WrpEnergy(points, masks, options);
    }

    std::optional<std::array<double, kChannels>> EncodedWrpEnergy() override {
        if (!joinedEncoded_) return std::nullopt;
        return deviceEnergy_;
    }

    void NextSplatAccumulates() override { nextAccumulates_ = true; }

    // A GPU; lavapipe's device is the host's own cores (its frames and the host's writes would
    // share them).
    bool DeviceBesideHost() const override { return !context_.IsCpuDevice(); }

    void UseDevicePoints(const DevicePoints& points) override { devicePoints_ = points; }

    bool ReadsDevicePoints() const override { return devicePrepare_ && !VulkanHostPointsForced(); }

    bool TakesDevicePoints(const DevicePoints& points) override {
        if (!ReadsDevicePoints() || points.copy == 0) return false;
        bool held = false;
        context_.WithFramePoints([&](const DeviceFramePoints& onDevice) {
            held = onDevice.copy == points.copy && onDevice.count == points.deviceOnly &&
                   (!points.masks || onDevice.masks);
        });
        return held;
    }

    void Splat(const HologramPoints& points, const uint16_t* masks, KernelStats& kernel) override {
        HOLO_CHECK(!submitted_);  // the frame in flight is collected (Encode) first
        EnsureCreated();
        // Points on the device only were checked there (the projection's flags).
        HOLO_CHECK(!devicePoints_.deviceOnly || (devicePrepare_ && points.empty() && !masks));
        if (!devicePoints_.deviceOnly) CheckHologramPoints(points);
        // The preparation joins the frame's command buffer where the bins' buffer was sized by
        // an earlier frame (a frame that outgrows it is recorded again, Encode), or there are no
        // bins (the mesh path's draws come from the device's counts, indirect), and nothing
        // will be accumulated onto the planes (which a second recording would add twice).
        joined_ = devicePrepare_ && (mesh_ || binsMeasured_) && !std::exchange(nextAccumulates_, false) &&
                  !PrepareWaitForced();
        readsFramePoints_ = false;
        if (devicePrepare_)
            PrepareDevice(points, masks, kernel);
        else
            PrepareHost(points, masks, kernel);
        devicePoints_ = DevicePoints{};
        pendingKernel_ = &kernel;  // its fragments arrive with the frame, in Encode()
        RecordSplat(joined_ ? kPrepareAll : kPrepareNone);
    }

    // The preparation on the device (docs/gpu.md "Preparation on the device"): the points and
    // masks go up as they are, prepare.comp prepares every disk (disk_math.h, the CPU's
    // arithmetic) and counts its bins, scan.comp turns the counts into offsets; one wait for
    // the number of disk-tile pairs (the bins' buffer is grown to it), then the binning and
    // the sort back into point order are recorded into the frame's command buffer before the
    // splat (RecordSplat).
    void PrepareDevice(const HologramPoints& points, const uint16_t* hostMasks, KernelStats& kernel) {
        const DevicePoints device = std::exchange(devicePoints_, DevicePoints{});
        const std::size_t n = device.deviceOnly ? device.deviceOnly : points.size();
        const bool masks = device.deviceOnly ? device.masks : hostMasks != nullptr;
        const uint64_t copy = device.copy;
        const bool weighted = device.visibilityWeighted;
        HOLO_CHECK(!weighted || masks);  // the weights are the masks'
        EnsureDisks(n);
        EnsurePoints(n);
        // Where the device's projection (and occlusion rays) left these very points, the
        // preparation reads them there, holding them in use until it is done, and applies the
        // visibility weights that the host's amplitudes carry (the uploaded ones come weighted).
        context_.WithFramePoints([&](const DeviceFramePoints& onDevice) {
            const bool read = copy != 0 && onDevice.copy == copy && onDevice.count == n && n > 0 &&
                              (!masks || onDevice.masks) && !VulkanHostPointsForced();
            // Nothing on the host to upload: TakesDevicePoints said the device holds them.
            HOLO_CHECK(read || !device.deviceOnly);
            if (read) {
                BindBuffers(prepareDeviceSet_,
                            {prepareFrame_.buffer, onDevice.points, masks ? onDevice.masks : masks_.buffer,
                             disks_.buffer, binCounts_.buffer, binCursor_.buffer, tileDisks_.buffer, energy_.buffer,
                             drawCounts_.buffer, drawOffsets_.buffer, drawList_.buffer, drawRanges_.buffer,
                             drawCommands_.buffer});
                uploadedPoints_ = 0;
            } else {
                UploadPoints(points, hostMasks);
            }
            readsFramePoints_ = read;
            // Their count where the device still holds it (the rays' submission not yet waited
            // for): `n` is its bound, the launches' size; the shaders stop at the count, copied
            // into the frame's constants before pass 0 (RecordPreparation).
            pointsCount_ = read ? onDevice.countBuffer : VK_NULL_HANDLE;
            pointsCountOffset_ = onDevice.countOffset;
            preparePointsSet_ = read ? prepareDeviceSet_ : prepareSet_;
            WritePrepareFrame(n, masks ? (read ? kMasksWords : kMasksHalves) : kNoMasks, read && weighted);
            binOnDevice_ = n != 0;
            prepareWaits_ = 0;
            prepareMs_ = 0.0;
            if (!joined_) RunPreparation(kernel);
        });
    }

    // The points and masks packed for prepare.comp (GpuProjectedPoint, the masks as they lie).
    void UploadPoints(const HologramPoints& points, const uint16_t* masks) {
        const std::size_t n = points.size();
        auto* packed = static_cast<GpuProjectedPoint*>(points_.mapped);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
            for (std::size_t i = range.begin(); i != range.end(); ++i)
                packed[i] = GpuProjectedPoint{points.x[i],         points.y[i],     points.depth[i], 0.0,
                                              points.amplitude[i], points.phase[i], points.channel[i], 0u};
        });
        if (masks && n) std::memcpy(masks_.mapped, masks, n * sizeof(uint16_t));
        uploadedPoints_ = n;
    }

    // The frame's constants for prepare.comp (GpuPrepareFrame) over n points, and its launch.
    // visibilityWeight: the shader weights the amplitudes (GpuPrepareFrame::visibilityWeight).
    void WritePrepareFrame(std::size_t n, uint32_t maskLayout, bool visibilityWeight) {
        GpuPrepareFrame frame{};
        for (int c = 0; c < kChannels; ++c) {
            const DiskOptics& o = optics_[std::size_t(c)];
            frame.optics[c] = GpuDiskOptics{o.wavelength,       o.pitch,           o.radiusScale,
                                            o.tanThetaMax,      uint32_t(o.inverseR), uint32_t(o.allowSeries),
                                            uint32_t(o.energyAmplitude), 0u};
        }
        const std::size_t planeCount = planes_.depths.size();
        HOLO_CHECK(planeCount >= 1 && planeCount <= HOLO_PREPARE_MAX_PLANES);
        for (std::size_t k = 0; k < planeCount; ++k) frame.planeDepths[k] = planes_.depths[k];
        frame.pitch = layout_.grid.pitch;
        frame.gridWidth = width_;
        frame.gridHeight = height_;
        frame.tilesX = tilesX_;
        frame.tileCount = tileCount_;
        frame.count = uint32_t(n);
        frame.planeCount = uint32_t(planeCount);
        frame.hasMasks = maskLayout;
        frame.visibilityWeight = uint32_t(visibilityWeight);
        frame.drawLists = mesh_ ? 1u : 0u;
        // Joined: the bins hold what their buffer does (a frame beyond it is recorded again);
        // otherwise the buffer is grown to the frame's total before pass 1 (SetBinCapacity).
        binCapacity_ = joined_ && !mesh_ ? JoinedBinCapacity() : ~0u;
        frame.binCapacity = binCapacity_;
        for (int c = 0; c < kChannels; ++c) frame.energyTanThetaMax[c] = options_.slm.TanThetaMax(c);
        frame.launchWidth = PrepareLaunchWidth(n);
        prepareGroups_[0] = (frame.launchWidth + HOLO_PREPARE_GROUP - 1) / HOLO_PREPARE_GROUP;
        prepareGroups_[1] = uint32_t((n + frame.launchWidth - 1) / frame.launchWidth);
        preparePoints_ = n;
        prepareWorkgroups_ = n ? std::size_t(prepareGroups_[0]) * prepareGroups_[1] : 0;
        frame.drawDisks = mesh_ ? MeshDrawDisks() : HOLO_FAN_CHUNK;
        drawChunks_ = DrawChunks(n, frame.drawDisks);
        frame.drawChunks = mesh_ ? drawChunks_ : 0u;
        frame.drawGroups = uint32_t(prepareWorkgroups_);
        std::memcpy(prepareFrame_.mapped, &frame, sizeof(frame));
        // The mesh path's draw lists: a count per slot and workgroup, scanned as the bins are.
        const std::size_t drawCounts = planeSlots_ * prepareWorkgroups_;
        if (mesh_ && drawCounts > std::size_t(kScanBlock) * kScanBlock)
            ThrowInput("render.splat = \"mesh\": the frame's {} points on {} need {} draw-list counts, more "
                       "than the device's preparation scans ({}); fewer points or recording planes, or "
                       "render.splat = \"compute\"",
                       n, DescribePlanes(planes_), drawCounts, std::size_t(kScanBlock) * kScanBlock);
    }

    // What the tile bins of a joined frame hold: their buffer, or HOLO_VULKAN_BIN_CAPACITY's bound.
    uint32_t JoinedBinCapacity() const {
        const std::size_t buffer = tileDisks_.size / sizeof(uint32_t);
        return uint32_t(std::min<std::size_t>({buffer, std::size_t(~0u) - 1, std::size_t(BinCapacityBound())}));
    }

    // pass 1's bound on the bins (GpuPrepareFrame::binCapacity), in the frame's constants.
    void SetBinCapacity(uint32_t capacity) {
        binCapacity_ = capacity;
        std::memcpy(static_cast<uint8_t*>(prepareFrame_.mapped) + offsetof(GpuPrepareFrame, binCapacity), &capacity,
                    sizeof(capacity));
    }

    // Records prepare.comp pass 0 on the points of preparePointsSet_ (unless `scanOnly`: the
    // counts are those of the frame recorded before), the scan of the counts into the bins'
    // offsets, bounded by binCapacity_ (scan.comp), and the copies of the totals and the
    // workgroups' energies to the host's buffers.
    void RecordPreparation(VkCommandBuffer commands, bool scanOnly) {
        const std::size_t bins = planeSlots_ * std::size_t(tileCount_);
        const uint32_t blocks = uint32_t((bins + kScanBlock - 1) / kScanBlock);
        const std::size_t groups = prepareWorkgroups_;
        const std::size_t drawCounts = planeSlots_ * groups;
        const uint32_t drawBlocks = uint32_t((drawCounts + kScanBlock - 1) / kScanBlock);
        if (!scanOnly) {
            if (readsFramePoints_) {
                // The rays' writes of the points, masks and count, in an earlier submission that
                // the host may not have waited for: visible to this one's reads.
                VkMemoryBarrier written{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
                written.srcAccessMask = VK_ACCESS_MEMORY_WRITE_BIT;
                written.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_TRANSFER_READ_BIT;
                vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT,
                                     VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1,
                                     &written, 0, nullptr, 0, nullptr);
            }
            if (readsFramePoints_ && pointsCount_) {
                const VkBufferCopy count{pointsCountOffset_, offsetof(GpuPrepareFrame, count), sizeof(uint32_t)};
                vkCmdCopyBuffer(commands, pointsCount_, prepareFrame_.buffer, 1, &count);
            }
            vkCmdFillBuffer(commands, binCounts_.buffer, 0, VK_WHOLE_SIZE, 0u);
            Barrier(commands);
            if (preparePoints_) {
                const uint32_t pass = 0;
                Dispatch(commands, context_.PrepareKernel(), preparePointsSet_, &pass, sizeof(pass),
                         prepareGroups_[0], prepareGroups_[1]);
            }
        }
        for (uint32_t pass = 0; pass < 3; ++pass) {
            const ScanPush push{uint32_t(bins), pass, binCapacity_};
            Dispatch(commands, context_.ScanKernel(), scanSet_, &push, sizeof(push), pass == 1 ? 1u : blocks, 1);
        }
        if (scanOnly) return;
        for (uint32_t pass = 0; mesh_ && drawCounts && pass < 3; ++pass) {
            const ScanPush push{uint32_t(drawCounts), pass};
            Dispatch(commands, context_.ScanKernel(), drawScanSet_, &push, sizeof(push), pass == 1 ? 1u : drawBlocks, 1);
        }
        // The whole 64-bit total (scan.comp's blocks[blockCount]) and the binned points.
        const VkBufferCopy totals[2] = {{blocks * sizeof(uint64_t), 0, sizeof(uint64_t)},
                                        {bins * sizeof(uint32_t), sizeof(uint64_t), sizeof(uint32_t)}};
        vkCmdCopyBuffer(commands, scanBlocks_.buffer, prepareTotals_.buffer, 1, &totals[0]);
        vkCmdCopyBuffer(commands, binCounts_.buffer, prepareTotals_.buffer, 1, &totals[1]);
        // Each workgroup's energy per channel, for the colour balance (WrpEnergy).
        const VkBufferCopy energies{0, 0, std::max<VkDeviceSize>(groups * kChannels * sizeof(double), 8)};
        if (groups) vkCmdCopyBuffer(commands, energy_.buffer, energyHost_.buffer, 1, &energies);
        Barrier(commands);  // pass 1 binds what the copies read
    }

    // The preparation's totals as the host reads them once its commands ran: the disk-tile
    // pairs (the whole 64-bit total) and the binned points; the colour balance summed.
    struct PrepareTotals {
        uint64_t diskTiles = 0;
        uint32_t binnedPoints = 0;
    };
    PrepareTotals ReadPreparationTotals() {
        PrepareTotals totals;
        std::memcpy(&totals.diskTiles, prepareTotals_.mapped, sizeof(totals.diskTiles));
        std::memcpy(&totals.binnedPoints, static_cast<const uint8_t*>(prepareTotals_.mapped) + sizeof(uint64_t),
                    sizeof(totals.binnedPoints));
        deviceEnergy_ = SumWrpEnergyBlocks(static_cast<const double*>(energyHost_.mapped), prepareWorkgroups_);
        energyOnDevice_ = true;
        binsMeasured_ = true;
        return totals;
    }

    // The preparation as its own submission (the first frame on these planes, a frame that
    // accumulates, HOLO_VULKAN_PREPARE_WAIT): pass 0 and the scan, then the wait for the totals, the bins'
    // buffer grown to them.
    void RunPreparation(KernelStats& kernel) {
        context_.BeginCommands(prepareSlot_);
        VkCommandBuffer commands = prepareSlot_.commands;
        if (prepareSlot_.queries) vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, prepareSlot_.queries, 0);
        RecordPreparation(commands, false);
        if (prepareSlot_.queries)
            vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, prepareSlot_.queries, 1);
        BarrierToHost(commands);
        context_.SubmitCommands(prepareSlot_);
        const PrepareTotals totals = ReadPreparationTotals();
        prepareMs_ = prepareSlot_.queries ? context_.TimestampMs(prepareSlot_, 0, 1) : 0.0;
        if (!mesh_) {  // the tile bins: the mesh path has none
            CheckDiskTiles(preparePoints_, totals.diskTiles);
            // Room for the next frames to join their preparation to the splat (Encode).
            EnsureTileDisks(std::size_t(totals.diskTiles + totals.diskTiles / 4));
            SetBinCapacity(uint32_t(std::min<std::size_t>(tileDisks_.size / sizeof(uint32_t), ~0u - 1)));
        }
        kernel.points += totals.binnedPoints;
        kernel.diskTiles += totals.diskTiles;
        prepareWaits_ = 1;
    }

    // The bins' offsets are 32-bit.
    void CheckDiskTiles(std::size_t points, uint64_t diskTiles) const {
        if (diskTiles >= (uint64_t(1) << 32))
            ThrowInput("render.backend = \"vulkan\": the frame's {} points reach {} tiles of {} x {} pixels in "
                       "all, more than the splat's 32-bit bins hold ({}); fewer points or smaller disks "
                       "(hologram.wrp = \"auto\" or more recording planes)",
                       points, diskTiles, kTile, kTile, DescribePlanes(planes_));
    }

    // The preparation on the host: the CPU's own PrepareDisk and a counting sort into the bins.
    void PrepareHost(const HologramPoints& points, const uint16_t* masks, KernelStats& kernel) {
        const std::size_t n = points.size();
        energyOnDevice_ = false;
        // Prepare on the host, the CPU's own PrepareDisk on the point's own plane (signed depth,
        // pipeline/hologram.cpp SplatPlanes): whatever it computes reaches the shader unchanged.
        prepared_.resize(n);
        planeOf_.resize(n);
        if (mesh_) meshSlot_.resize(n);
        EnsureDisks(n);
        auto* gpuDisks = static_cast<GpuDisk*>(disks_.mapped);
        const std::size_t planeCount = planes_.depths.size();
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& range) {
            for (std::size_t i = range.begin(); i != range.end(); ++i) {
                const int c = points.channel[i];
                const int k = planeCount > 1 ? planes_.PlaneOf(points.depth[i]) : 0;
                planeOf_[i] = uint32_t(k * kChannels + c);
                prepared_[i] = PrepareDisk(optics_[c], layout_.grid, points.x[i], points.y[i],
                                           points.depth[i] - planes_.depths[std::size_t(k)], points.amplitude[i],
                                           points.phase[i], masks ? masks[i] : kAllSegments);
                gpuDisks[i] = GpuDiskOf(prepared_[i], planeOf_[i]);
            }
        });
        // Bin: a counting sort by (plane, tile), disks in point order within a bin.
        const std::size_t bins = planeSlots_ * std::size_t(tileCount_);
        auto* offsets = static_cast<uint32_t*>(offsets_.mapped);
        std::fill(offsets, offsets + bins + 1, 0u);
        uint64_t binnedPoints = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t base = std::size_t(planeOf_[i]) * std::size_t(tileCount_);
            bool any = false;
            ForEachTile(prepared_[i], width_, height_, tilesX_, [&](int tile) {
                ++offsets[base + std::size_t(tile) + 1];
                any = true;
            });
            binnedPoints += any;
            if (mesh_) meshSlot_[i] = any ? planeOf_[i] : kNotDrawn;
        }
        uint64_t total = 0;
        for (std::size_t b = 0; b < bins; ++b) total += offsets[b + 1];
        CheckDiskTiles(n, total);
        for (std::size_t b = 0; b < bins; ++b) offsets[b + 1] += offsets[b];
        EnsureTileDisks(offsets[bins]);
        cursor_.assign(offsets, offsets + bins);
        auto* tileDisks = static_cast<uint32_t*>(tileDisks_.mapped);
        for (std::size_t i = 0; i < n && !mesh_; ++i) {
            const std::size_t base = std::size_t(planeOf_[i]) * std::size_t(tileCount_);
            ForEachTile(prepared_[i], width_, height_, tilesX_,
                        [&](int tile) { tileDisks[cursor_[base + std::size_t(tile)]++] = uint32_t(i); });
        }
        kernel.points += binnedPoints;
        kernel.diskTiles += offsets[bins];
        binOnDevice_ = false;
    }

    // What of the device's preparation the frame's command buffer records before the binning:
    // none (the host prepared, or the preparation was its own submission), all of it (joined),
    // or the scan again (the frame recorded again with its bins' buffer grown, Encode).
    enum PrepareStep { kPrepareNone, kPrepareAll, kPrepareScan };

    // Records the frame's splat: every tile of every plane is written (so no clear), binned
    // or not; with the preparation on the device, the binning and the sort first.
    void RecordSplat(PrepareStep step) {
        CheckVulkan(vkResetCommandBuffer(slot_.commands, 0), "vkResetCommandBuffer");
        VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
        begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
        CheckVulkan(vkBeginCommandBuffer(slot_.commands, &begin), "vkBeginCommandBuffer");
        if (slot_.queries) {
            vkCmdResetQueryPool(slot_.commands, slot_.queries, 0, kTimestamps);
            vkCmdWriteTimestamp(slot_.commands, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, slot_.queries, kStart);
        }
        if (step != kPrepareNone) RecordPreparation(slot_.commands, step == kPrepareScan);
        if (slot_.queries)
            vkCmdWriteTimestamp(slot_.commands, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, slot_.queries, kPrepared);
        const SplatPush push{width_,
                             height_,
                             tilesX_,
                             tileCount_,
                             options_.hologram.trig == TrigMode::Fast ? 1 : 0,
                             uint32_t(planePixels_),
                             kCotEighthPi,
                             kCotQuarterPi,
                             kCotThreeEighthsPi};
        if (binOnDevice_) {
            // Pass 1: the tiles' bins, put back in point order by the sort, or the mesh path's
            // draw lists, in point order as written.
            const uint32_t pass = 1;
            Dispatch(context_.PrepareKernel(), prepareSet_, &pass, sizeof(pass), prepareGroups_[0], prepareGroups_[1]);
            const uint32_t tiles = uint32_t(tileCount_);
            if (!mesh_)
                Dispatch(context_.SortKernel(), sortSet_, &tiles, sizeof(tiles), uint32_t(tileCount_),
                         uint32_t(planeSlots_));
            // Pass 3: the mesh path's draws, their ranges and indirect commands.
            const uint32_t draws = uint32_t(planeSlots_) * drawChunks_, drawPass = 3;
            if (mesh_)
                Dispatch(context_.PrepareKernel(), prepareSet_, &drawPass, sizeof(drawPass),
                         (draws + HOLO_PREPARE_GROUP - 1) / HOLO_PREPARE_GROUP, 1, false);
        }
        if (mesh_ && binOnDevice_) {  // render.splat = "mesh" on the device's draw lists and disks
            VkMemoryBarrier written{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            written.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
            written.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_INDIRECT_COMMAND_READ_BIT;
            vkCmdPipelineBarrier(slot_.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                                 VK_PIPELINE_STAGE_DRAW_INDIRECT_BIT | VK_PIPELINE_STAGE_MESH_SHADER_BIT_EXT |
                                     VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT,
                                 0, 1, &written, 0, nullptr, 0, nullptr);
            mesh_->RecordIndirect(slot_.commands, disks_, drawList_, drawRanges_, drawCommands_, drawChunks_,
                                  push.fastTrig != 0, fragments_, wrp_);
        } else if (mesh_)  // render.splat = "mesh": the same disks, drawn (vulkan_mesh_splat.h)
            mesh_->Record(slot_.commands, disks_, meshSlot_, push.fastTrig != 0, fragments_, wrp_);
        else
            Dispatch(context_.SplatKernel(), splatSet_, &push, sizeof(push), uint32_t(tileCount_),
                     uint32_t(planeSlots_));
        recording_ = true;
        splatMarked_ = propagated_ = false;
    }

    void Accumulate(bool first) override {
        HOLO_CHECK(recording_);
        HOLO_CHECK(!joined_);  // NextSplatAccumulates came first: the frame is not recorded twice
        if (!total_.buffer) {
            total_ = context_.CreateBuffer(VkDeviceSize(planeSlots_ * planePixels_ * sizeof(Complex)), kStorage,
                                           MemoryUse::Device);
            Bind(accumulateSet_, {&wrp_, &total_});
        }
        const AccumulatePush push{uint32_t(planeSlots_ * planePixels_), first ? 1u : 0u};
        Dispatch(context_.AccumulateKernel(), accumulateSet_, &push, sizeof(push), Groups(push.count, 16384), 1);
    }

    void Propagate() override {
        HOLO_CHECK(recording_);
        MarkSplatDone();
        propagated_ = true;
        if (planes_.onSlm) {  // recorded on the SLM plane itself: nothing to propagate
            if (slot_.queries)
                vkCmdWriteTimestamp(slot_.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, slot_.queries, kPropagateDone);
            return;
        }
        const uint32_t planeCount = uint32_t(planes_.depths.size());
        // DESIGN.md: the SLM field is the WRP field propagated by -z_w (-(z_w - depth_k) from plane k).
        if (!linear_) {
            // In place on the planes: all of them forward, their products with the transfer
            // functions summed into plane 0's slots, those three inverse.
            forward_->Record(slot_.commands, false);
            Barrier(slot_.commands);
            if (planeCount == 1) {
                const uint32_t count = uint32_t(kChannels * planePixels_);
                Dispatch(context_.MultiplyKernel(), multiplySet_, &count, sizeof(count), Groups(count, 16384), 1);
            } else {
                const SpectrumSumPush push{uint32_t(kChannels * planePixels_), planeCount,
                                           uint32_t(kChannels * planePixels_), 0, 1};
                Dispatch(context_.SpectrumSumKernel(), sumSet_, &push, sizeof(push), Groups(push.count, 16384), 1);
            }
            (inverse_ ? inverse_ : forward_)->Record(slot_.commands, true);
        } else {
            // Linear padding: each plane's three channels embedded in the larger grid, forward,
            // its products added into the sum (or, for one plane, multiplied in place); one inverse.
            const uint32_t count = uint32_t(kChannels * fftPixels_);
            for (uint32_t k = 0; k < planeCount; ++k) {
                const EmbedPush embed{width_,     height_,    fftLayout_.gridWidth,
                                      fftLayout_.gridHeight,  fftLayout_.inX,
                                      fftLayout_.inY,         uint32_t(k * kChannels * planePixels_), count};
                Dispatch(context_.EmbedKernel(), embedSet_, &embed, sizeof(embed), Groups(count, 16384), 1);
                forward_->Record(slot_.commands, false);
                Barrier(slot_.commands);
                if (planeCount == 1) {
                    Dispatch(context_.MultiplyKernel(), multiplySet_, &count, sizeof(count), Groups(count, 16384), 1);
                } else {
                    const SpectrumSumPush push{count, 1, 0, k * count, k == 0 ? 1u : 0u};
                    Dispatch(context_.SpectrumSumKernel(), sumSet_, &push, sizeof(push), Groups(count, 16384), 1);
                }
            }
            forward_->Record(slot_.commands, true, &output_buffer().buffer);
        }
        if (slot_.queries) vkCmdWriteTimestamp(slot_.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, slot_.queries, kPropagateDone);
        Barrier(slot_.commands);
    }

    void Submit(bool fields) override {
        HOLO_CHECK(recording_);
        recording_ = false;
        MarkSplatDone();
        const bool doublePhase = options_.encode.doublePhase;
        readFields_ = fields;
        const bool readFields = readFields_;
        // Without Propagate() (holo field --no-propagate) the propagation took no time.
        if (slot_.queries && !propagated_)
            vkCmdWriteTimestamp(slot_.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, slot_.queries, kPropagateDone);
        // The SLM window of the planes, or of the linear padding's grid once propagated there.
        const OutputView& view = views_[linear_ && propagated_ ? 1 : 0];
        EncodePush push{view.width,       uint32_t(view.stride), view.x, view.y,
                        layout_.slmWidth, layout_.slmHeight,     words_, detail::kBinsPerRadian, 0};
        if (doublePhase) {
            // Each channel's largest squared amplitude first (its scale), then the coding.
            vkCmdFillBuffer(slot_.commands, peak_.buffer, 0, VK_WHOLE_SIZE, 0u);
            Barrier(slot_.commands);
            push.mode = 1;
            Dispatch(context_.EncodeKernel(), view.encodeSet, &push, sizeof(push), Groups(words_, 4096), kChannels);
            push.mode = 2;
        }
        Dispatch(context_.EncodeKernel(), view.encodeSet, &push, sizeof(push), Groups(words_, 4096), kChannels, false);
        if (readFields) {
            EnsureFieldReadback();
            vkCmdCopyBuffer(slot_.commands, view.buffer->buffer, fieldReadback_.buffer, uint32_t(view.regions.size()),
                            view.regions.data());
        }
        if (slot_.queries) vkCmdWriteTimestamp(slot_.commands, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, slot_.queries, kEncodeDone);
        BarrierToHost(slot_.commands);
        CheckVulkan(vkEndCommandBuffer(slot_.commands), "vkEndCommandBuffer");
        {
            std::lock_guard<std::mutex> guard(context_.QueueMutex());
            VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
            submit.commandBufferCount = 1;
            submit.pCommandBuffers = &slot_.commands;
            CheckVulkan(vkQueueSubmit(context_.Queue(), 1, &submit, slot_.fence), "vkQueueSubmit");
        }
        submitted_ = true;
        // The joined preparation reads the rays' points in this submission: they are kept until
        // it is done (VulkanContext::HoldFramePointsReader).
        if (joined_ && readsFramePoints_) context_.HoldFramePointsReader(slot_.fence);
    }

    void Encode(std::array<std::vector<uint8_t>, kChannels>& levels, std::array<ComplexPlane, kChannels>* fields,
                Stats& stats) override {
        if (!submitted_) Submit(fields != nullptr);
        HOLO_CHECK(readFields_ || !fields);  // Submit(false) was told no fields would be asked for
        submitted_ = false;
        const bool readFields = readFields_;
        WaitForFrame();
        joinedEncoded_ = joined_;
        if (joined_) FinishJoinedPreparation(stats);
        // Non-coherent readback memory would need vkInvalidateMappedMemoryRanges; CreateBuffer
        // asks for coherent memory.

        // The fragments each workgroup added, summed here (kernel stats of the frame).
        if (pendingKernel_) {
            const auto* counts = static_cast<const uint32_t*>(fragments_.mapped);
            uint64_t fragments = 0;
            for (std::size_t w = 0; w < planeSlots_ * std::size_t(tileCount_); ++w) fragments += counts[w];
            pendingKernel_->fragments += fragments;
            pendingKernel_ = nullptr;
        }

        // Read back: the levels are packed four to a uint32 in pixel order, which in memory
        // (little-endian) is the byte order of the levels themselves.
        std::array<ComplexPlane, kChannels> slm;
        if (readFields) {
            stats.Count("fields_read_back_bytes", int64_t(kChannels * slmPixels_ * sizeof(Complex)));
            const auto* values = static_cast<const Complex*>(fieldReadback_.mapped);
            for (int c = 0; c < kChannels; ++c) {
                slm[c] = ComplexPlane(layout_.slmWidth, layout_.slmHeight);
                std::memcpy(slm[c].data.data(), values + std::size_t(c) * slmPixels_, slmPixels_ * sizeof(Complex));
            }
        }
        const auto* packed = static_cast<const uint8_t*>(levels_.mapped);
        for (int c = 0; c < kChannels; ++c) {
            levels[c].resize(slmPixels_);
            std::memcpy(levels[c].data(), packed + std::size_t(c) * words_ * 4, slmPixels_);
        }
        if (fields) *fields = std::move(slm);

        if (slot_.queries) {
            uint64_t ticks[kTimestamps];
            CheckVulkan(vkGetQueryPoolResults(context_.Device(), slot_.queries, 0, kTimestamps, sizeof(ticks), ticks,
                                              sizeof(uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
                        "vkGetQueryPoolResults");
            const double msPerTick = double(context_.TimestampPeriodNs()) * 1e-6;
            auto span = [&](int a, int b) { return double(ticks[b] - ticks[a]) * msPerTick; };
            // A joined preparation is the span before kPrepared; its own submission's, prepareMs_.
            stats.AddTime("gpu_splat", span(kPrepared, kSplatDone));
            stats.AddTime("gpu_propagate", span(kSplatDone, kPropagateDone));
            stats.AddTime("gpu_encode", span(kPropagateDone, kEncodeDone));
            if (devicePrepare_) stats.AddTime("gpu_prepare", prepareMs_ + span(kStart, kPrepared));
            stats.AddTime("gpu_total", span(kStart, kEncodeDone) + (devicePrepare_ ? prepareMs_ : 0.0));
        }
        if (devicePrepare_) stats.Count("splat_prepare_waits", prepareWaits_);
        if (devicePrepare_ && uploadedPoints_) stats.Count("splat_points_uploaded", int64_t(uploadedPoints_));
        stats.labels["device_splat_prepare"] = devicePrepare_ ? context_.DeviceName() : std::string("cpu");
        stats.labels["device"] = context_.DeviceName();
        if (!diskCacheReported_) ReportDiskCaches(stats);
    }

  private:
    // The frame's fence waited for and reset; the rays' points it read released first.
    void WaitForFrame() {
        CheckVulkan(vkWaitForFences(context_.Device(), 1, &slot_.fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
        context_.ReleaseFramePointsReader(slot_.fence);
        CheckVulkan(vkResetFences(context_.Device(), 1, &slot_.fence), "vkResetFences");
    }

    // A joined preparation's totals, read with the frame. Where the frame's disk-tile pairs
    // outgrew the bins (scan.comp and pass 1 kept inside them, so some disks were left out),
    // the bins' buffer grows and the frame is recorded again from the scan on (the counts and
    // disks pass 0 left are the frame's own), submitted and waited for; either way the buffer
    // keeps a quarter more than the frame needed, for the next ones.
    void FinishJoinedPreparation(Stats& stats) {
        joined_ = false;
        const PrepareTotals totals = ReadPreparationTotals();
        if (!mesh_) {  // the mesh path has no tile bins
            CheckDiskTiles(preparePoints_, totals.diskTiles);
            EnsureTileDisks(std::size_t(totals.diskTiles + totals.diskTiles / 4));
        }
        if (!mesh_ && totals.diskTiles > binCapacity_) {
            SetBinCapacity(uint32_t(std::min<std::size_t>(tileDisks_.size / sizeof(uint32_t), ~0u - 1)));
            const bool propagate = propagated_;
            readsFramePoints_ = false;  // the scan on: pass 0 is not recorded again
            RecordSplat(kPrepareScan);
            if (propagate) Propagate();
            Submit(readFields_);
            submitted_ = false;
            WaitForFrame();
            stats.Count("splat_recorded_again", 1);
        }
        if (pendingKernel_) {
            pendingKernel_->points += totals.binnedPoints;
            pendingKernel_->diskTiles += totals.diskTiles;
        }
    }

    // After the first frame (docs/gpu.md "Caches on disk"): which of the frame's VkFFT plans
    // came from disk, how much of the pipeline cache did, and the pipeline cache saved with
    // what this first frame added to it.
    void ReportDiskCaches(Stats& stats) {
        diskCacheReported_ = true;
        int64_t loaded = 0, compiled = 0;
        for (const VulkanFft* fft : {forward_.get(), inverse_.get()})
            if (fft) ++(fft->LoadedFromDisk() ? loaded : compiled);
        stats.Count("vkfft_plans_loaded", loaded);
        stats.Count("vkfft_plans_compiled", compiled);
        stats.Count("vulkan_pipeline_cache_loaded_bytes", int64_t(context_.PipelineCacheLoadedBytes()));
        context_.SavePipelineCache();
    }

    static constexpr VkBufferUsageFlags kStorage =
        VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;

    // Where the encoder and the field read-back find the SLM window: [0] the planes' own grid,
    // [1] the linear padding's.
    struct OutputView {
        VulkanBuffer* buffer = nullptr;
        int width = 0;
        std::size_t stride = 0;  // values per channel plane
        int x = 0, y = 0;
        VkDescriptorSet encodeSet = VK_NULL_HANDLE;
        std::vector<VkBufferCopy> regions;
    };

    // The sizes of a layout of recording planes, checked; the device's resources follow at the
    // first Splat (EnsureCreated), so that choosing the planes builds no plan twice.
    void Configure(const RecordingPlanes& planes) {
        planes_ = planes;
        layout_ = planes.onSlm ? SlmOnlyLayout(options_) : wrpLayout_;
        width_ = layout_.grid.width;
        height_ = layout_.grid.height;
        planePixels_ = std::size_t(width_) * std::size_t(height_);
        planeSlots_ = planes.depths.size() * kChannels;
        tilesX_ = (width_ + kTile - 1) / kTile;
        tileCount_ = tilesX_ * ((height_ + kTile - 1) / kTile);
        slmPixels_ = std::size_t(layout_.slmWidth) * std::size_t(layout_.slmHeight);
        words_ = uint32_t((slmPixels_ + 3) / 4);
        linear_ = !planes.onSlm && options_.propagate.padding == Padding::Linear;
        const SlmSpec& slm = options_.slm;
        if (linear_)
            fftLayout_ = ChoosePaddedLayout(width_, height_, slm.width, slm.height, slm.wavelengths[0],
                                            options_.hologram.wrpDistance, slm.pitch, Padding::Linear);
        else
            fftLayout_ = PaddedLayout{width_, height_, 0, 0, layout_.windowX, layout_.windowY};
        fftPixels_ = std::size_t(fftLayout_.gridWidth) * std::size_t(fftLayout_.gridHeight);
        // Where the SLM window is read from: the planes (propagated in place, straight onto the
        // SLM, or not propagated), or the linear padding's grid.
        views_[0] = OutputView{&wrp_, width_, planePixels_, layout_.windowX, layout_.windowY};
        views_[1] = OutputView{&output_buffer(), fftLayout_.gridWidth, fftPixels_, fftLayout_.outX, fftLayout_.outY};
        // One workgroup per tile and plane: Vulkan guarantees 65535 workgroups along x and y;
        // every index fits in 32 bits.
        const double values = double(planeSlots_) * double(std::max(planePixels_, linear_ ? fftPixels_ : 0));
        // The planes (and as many transfer-function values) are each one storage buffer.
        const double bytes = values * double(sizeof(Complex));
        if (bytes > double(context_.MaxStorageBufferRange()))
            ThrowInput("render.backend = \"vulkan\": the recording planes ({}, {} x {} each) need {:.0f} bytes, more "
                       "than the device {} lets one buffer span ({} bytes, maxStorageBufferRange); a smaller grid "
                       "or fewer planes (hologram.wrp = \"auto\", propagate.padding = \"guard\")",
                       DescribePlanes(planes), width_, height_, bytes, context_.DeviceName(),
                       context_.MaxStorageBufferRange());
        if (tileCount_ > 65535 || values >= double(uint64_t(1) << 31))
            ThrowInput("render.backend = \"vulkan\": the WRP grid {} x {} ({}) is too large for the Vulkan backend "
                       "(at most 65535 tiles of {} x {} pixels, 2^31 values over all planes)",
                       width_, height_, DescribePlanes(planes), kTile, kTile);
    }

    void EnsureCreated() {
        if (created_) return;
        try {
            Create();
        } catch (...) {
            Destroy();
            throw;
        }
        created_ = true;
    }

    // The buffer the SLM window is read from.
    VulkanBuffer& output_buffer() {
        if (!linear_) return wrp_;
        return planes_.depths.size() > 1 ? sum_ : work_;
    }

    void Create() {
        VkDevice device = context_.Device();
        const std::size_t planeCount = planes_.depths.size();
        const VkDeviceSize complexBytes = sizeof(Complex);
        wrp_ = context_.CreateBuffer(VkDeviceSize(planeSlots_ * planePixels_) * complexBytes, kStorage,
                                     MemoryUse::Device);
        if (linear_) {
            work_ = context_.CreateBuffer(VkDeviceSize(kChannels * fftPixels_) * complexBytes, kStorage,
                                          MemoryUse::Device);
            if (planeCount > 1)
                sum_ = context_.CreateBuffer(VkDeviceSize(kChannels * fftPixels_) * complexBytes, kStorage,
                                             MemoryUse::Device);
        }
        // The transfer functions: the CPU propagator's own (its caches, the disk's for the linear
        // padding's refined ones), one per plane and channel, uploaded once.
        const std::size_t transferPixels = linear_ ? fftPixels_ : planePixels_;
        if (!planes_.onSlm) {
            const VkDeviceSize transferBytes = VkDeviceSize(planeSlots_ * transferPixels) * complexBytes;
            transfer_ = context_.CreateBuffer(transferBytes, kStorage, MemoryUse::Device);
            VulkanBuffer staging = context_.CreateBuffer(transferBytes, kStorage, MemoryUse::Upload);
            try {
                auto* values = static_cast<Complex*>(staging.mapped);
                for (std::size_t k = 0; k < planeCount; ++k)
                    for (int c = 0; c < kChannels; ++c) {
                        const TransferSpec spec{options_.slm.wavelengths[c],
                                                -(options_.hologram.wrpDistance - planes_.depths[k]),
                                                options_.slm.pitch,
                                                fftLayout_.gridWidth,
                                                fftLayout_.gridHeight,
                                                std::nullopt,
                                                BandLimit::Matsushima,
                                                linear_ ? TransferSampling::Refined : TransferSampling::Grid};
                        SharedPropagator().CopyTransfer(spec, values + (k * kChannels + std::size_t(c)) * transferPixels);
                    }
                context_.SubmitAndWait([&](VkCommandBuffer commands) {
                    VkBufferCopy region{0, 0, transferBytes};
                    vkCmdCopyBuffer(commands, staging.buffer, transfer_.buffer, 1, &region);
                });
            } catch (...) {
                context_.DestroyBuffer(staging);
                throw;
            }
            context_.DestroyBuffer(staging);
        }
        lut_ = context_.CreateBuffer(VkDeviceSize(kChannels) * Lut::kTableSize, kStorage, MemoryUse::Upload);
        for (int c = 0; c < kChannels; ++c)
            std::memcpy(static_cast<uint8_t*>(lut_.mapped) + std::size_t(c) * Lut::kTableSize, luts_[c].Table(),
                        Lut::kTableSize);
        levels_ = context_.CreateBuffer(VkDeviceSize(kChannels) * words_ * 4, kStorage, MemoryUse::Readback);
        peak_ = context_.CreateBuffer(VkDeviceSize(kChannels) * sizeof(uint32_t), kStorage, MemoryUse::Device);
        const std::size_t bins = planeSlots_ * std::size_t(tileCount_);
        offsets_ = context_.CreateBuffer(VkDeviceSize(bins + 1) * sizeof(uint32_t), kStorage, DiskMemory());
        if (devicePrepare_) {
            HOLO_CHECK(bins <= std::size_t(kScanBlock) * kScanBlock);  // scan.comp's reach: 48 x 65535 bins fit
            binCounts_ = context_.CreateBuffer(VkDeviceSize(bins + 1) * sizeof(uint32_t), kStorage, MemoryUse::Device);
            binCursor_ = context_.CreateBuffer(VkDeviceSize(bins) * sizeof(uint32_t), kStorage, MemoryUse::Device);
            scanBlocks_ = context_.CreateBuffer(VkDeviceSize(kScanBlock + 1) * sizeof(uint64_t), kStorage,
                                                MemoryUse::Device);
            prepareFrame_ = context_.CreateBuffer(sizeof(GpuPrepareFrame), kStorage, MemoryUse::Upload);
            // The disk-tile pairs, the binned points, the draw lists' starts and end.
            prepareTotals_ = context_.CreateBuffer(2 * sizeof(uint64_t) + (planeSlots_ + 1) * sizeof(uint32_t),
                                                   kStorage, MemoryUse::Readback);
            drawScanBlocks_ = context_.CreateBuffer(VkDeviceSize(kScanBlock + 1) * sizeof(uint64_t), kStorage,
                                                    MemoryUse::Device);
            prepareSlot_ = context_.CreateCommandSlot(2);
        }
        fragments_ = context_.CreateBuffer(VkDeviceSize(bins) * sizeof(uint32_t), kStorage, MemoryUse::Readback);

        constexpr uint32_t kSets = 12;
        VkDescriptorPoolSize poolSize{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 64};
        VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
        poolInfo.maxSets = kSets;
        poolInfo.poolSizeCount = 1;
        poolInfo.pPoolSizes = &poolSize;
        CheckVulkan(vkCreateDescriptorPool(device, &poolInfo, nullptr, &descriptorPool_), "vkCreateDescriptorPool");
        VkDescriptorSetLayout layouts[kSets] = {
            context_.SplatKernel().setLayout,       context_.MultiplyKernel().setLayout,
            context_.EncodeKernel().setLayout,      context_.SpectrumSumKernel().setLayout,
            context_.EmbedKernel().setLayout,       context_.AccumulateKernel().setLayout,
            context_.EncodeKernel().setLayout,      context_.PrepareKernel().setLayout,
            context_.ScanKernel().setLayout,        context_.SortKernel().setLayout,
            context_.PrepareKernel().setLayout,     context_.ScanKernel().setLayout};
        VkDescriptorSetAllocateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
        setInfo.descriptorPool = descriptorPool_;
        setInfo.descriptorSetCount = devicePrepare_ ? kSets : kSets - 5;
        setInfo.pSetLayouts = layouts;
        VkDescriptorSet sets[kSets];
        CheckVulkan(vkAllocateDescriptorSets(device, &setInfo, sets), "vkAllocateDescriptorSets");
        splatSet_ = sets[0];
        multiplySet_ = sets[1];
        encodeSet_ = sets[2];
        sumSet_ = sets[3];
        embedSet_ = sets[4];
        accumulateSet_ = sets[5];
        encodePaddedSet_ = sets[6];
        if (devicePrepare_) {
            prepareSet_ = sets[7];
            scanSet_ = sets[8];
            sortSet_ = sets[9];
            prepareDeviceSet_ = sets[10];
            drawScanSet_ = sets[11];
            Bind(scanSet_, {&binCounts_, &offsets_, &binCursor_, &scanBlocks_});
            EnsurePoints(1);
        }
        EnsureDisks(1);  // 1024 at first (Grow), frames grow them
        EnsureTileDisks(1);
        if (!planes_.onSlm) {
            VulkanBuffer& spectra = linear_ ? work_ : wrp_;
            Bind(multiplySet_, {&spectra, &transfer_});
            if (planeCount > 1) Bind(sumSet_, {&spectra, &transfer_, linear_ ? &sum_ : &wrp_});
            if (linear_) Bind(embedSet_, {&wrp_, &work_});
        }
        Bind(encodeSet_, {&wrp_, &lut_, &levels_, &peak_});
        views_[0].encodeSet = encodeSet_;
        if (linear_) {
            Bind(encodePaddedSet_, {&output_buffer(), &lut_, &levels_, &peak_});
            views_[1].encodeSet = encodePaddedSet_;
        }
        for (OutputView& view : views_) view.regions = FieldRegions(view);

        slot_ = context_.CreateCommandSlot(kTimestamps);  // the frame's command buffer, fence, timestamps
        // The transforms: in place on the planes (all of them forward, plane 0's three inverse),
        // or on the linear padding's grid (three at a time, the inverse on the sum).
        if (options_.render.splat == SplatPath::Mesh)
            mesh_ = std::make_unique<MeshSplat>(context_, width_, height_, planeSlots_);
        if (linear_) {
            forward_ =
                std::make_unique<VulkanFft>(context_, fftCacheFolder_, fftLayout_.gridWidth,
                                            fftLayout_.gridHeight, kChannels, &work_.buffer, work_.size);
        } else if (!planes_.onSlm) {
            forward_ = std::make_unique<VulkanFft>(context_, fftCacheFolder_, width_, height_,
                                                   int(planeSlots_), &wrp_.buffer, wrp_.size);
            if (planeCount > 1)
                inverse_ = std::make_unique<VulkanFft>(context_, fftCacheFolder_, width_, height_, kChannels,
                                                       &wrp_.buffer,
                                                       VkDeviceSize(kChannels * planePixels_) * complexBytes);
        }
    }

    void Destroy() {
        VkDevice device = context_.Device();
        if (submitted_) vkWaitForFences(device, 1, &slot_.fence, VK_TRUE, UINT64_MAX);  // its buffers are in use
        if (slot_.fence) context_.ReleaseFramePointsReader(slot_.fence);
        submitted_ = joined_ = joinedEncoded_ = binsMeasured_ = false;
        forward_.reset();
        inverse_.reset();
        mesh_.reset();
        context_.DestroyCommandSlot(slot_);
        context_.DestroyCommandSlot(prepareSlot_);
        if (descriptorPool_) vkDestroyDescriptorPool(device, descriptorPool_, nullptr);
        for (VulkanBuffer* b : {&wrp_, &work_, &sum_, &total_, &transfer_, &lut_, &levels_, &peak_, &offsets_,
                                &fragments_, &disks_, &tileDisks_, &fieldReadback_, &points_, &masks_, &binCounts_, &binCursor_,
                                &scanBlocks_, &prepareFrame_, &prepareTotals_, &energy_, &energyHost_, &drawCounts_,
                                &drawOffsets_, &drawList_, &drawCursor_, &drawScanBlocks_, &drawRanges_, &drawCommands_})
            context_.DestroyBuffer(*b);
        descriptorPool_ = VK_NULL_HANDLE;
        created_ = recording_ = false;
        pendingKernel_ = nullptr;
    }

    void Bind(VkDescriptorSet set, std::initializer_list<const VulkanBuffer*> buffers) {
        std::vector<VkBuffer> handles;
        for (const VulkanBuffer* b : buffers) handles.push_back(b->buffer);
        BindBuffers(set, handles);
    }
    void BindBuffers(VkDescriptorSet set, const std::vector<VkBuffer>& buffers) {
        std::vector<VkDescriptorBufferInfo> infos;
        for (VkBuffer b : buffers) infos.push_back({b, 0, VK_WHOLE_SIZE});
        std::vector<VkWriteDescriptorSet> writes(infos.size());
        for (std::size_t k = 0; k < infos.size(); ++k) {
            writes[k] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
            writes[k].dstSet = set;
            writes[k].dstBinding = uint32_t(k);
            writes[k].descriptorCount = 1;
            writes[k].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
            writes[k].pBufferInfo = &infos[k];
        }
        vkUpdateDescriptorSets(context_.Device(), uint32_t(writes.size()), writes.data(), 0, nullptr);
    }

    // Records one compute dispatch and, unless told otherwise, the barrier after it.
    void Dispatch(const ComputeKernel& kernel, VkDescriptorSet set, const void* push, uint32_t pushBytes, uint32_t x,
                  uint32_t y, bool barrier = true) {
        Dispatch(slot_.commands, kernel, set, push, pushBytes, x, y, barrier);
    }
    static void Dispatch(VkCommandBuffer commands, const ComputeKernel& kernel, VkDescriptorSet set, const void* push,
                         uint32_t pushBytes, uint32_t x, uint32_t y, bool barrier = true) {
        RecordDispatch(commands, kernel, set, push, pushBytes, x, y);
        if (barrier) Barrier(commands);
    }

    // The splat's timestamp, once the splat (and any accumulation) is recorded.
    void MarkSplatDone() {
        if (splatMarked_) return;
        splatMarked_ = true;
        // The mesh path's last splat command is a copy.
        if (slot_.queries)
            vkCmdWriteTimestamp(slot_.commands, mesh_ ? VK_PIPELINE_STAGE_ALL_COMMANDS_BIT : VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT,
                                slot_.queries, kSplatDone);
    }

    // Grows a per-frame upload buffer to hold `count` items (doubling, so that frames of a
    // steady size allocate nothing); the splat's descriptor set follows.
    // With the preparation on the device the disks and bins live in device memory, the points
    // and masks go up; on the host the disks and bins go up.
    // One binding spans at most the device's maxStorageBufferRange: beyond, the frame is
    // refused with a message naming what it holds.
    void Grow(VulkanBuffer& buffer, std::size_t count, std::size_t itemBytes, MemoryUse use, const char* what,
              VkBufferUsageFlags usage = kStorage) {
        if (buffer.buffer && buffer.size >= count * itemBytes) return;
        const std::size_t most = std::size_t(context_.MaxStorageBufferRange()) / itemBytes;
        if (count > most)
            ThrowInput("render.backend = \"vulkan\": the frame's {} need {} bytes, more than the device {} lets "
                       "one buffer span ({} bytes, maxStorageBufferRange); fewer points or smaller disks "
                       "(hologram.wrp = \"auto\" or more recording planes)",
                       what, count * itemBytes, context_.DeviceName(), context_.MaxStorageBufferRange());
        std::size_t capacity = buffer.buffer ? buffer.size / itemBytes : 1024;
        while (capacity < count) capacity *= 2;
        capacity = std::min(capacity, most);
        context_.DestroyBuffer(buffer);  // no frame in flight: Encode() waited for it
        buffer = context_.CreateBuffer(VkDeviceSize(capacity * itemBytes), usage, use);
        if (disks_.buffer && tileDisks_.buffer) Bind(splatSet_, {&disks_, &offsets_, &tileDisks_, &wrp_, &fragments_});
        if (devicePrepare_ && disks_.buffer && tileDisks_.buffer && points_.buffer && masks_.buffer && energy_.buffer &&
            drawList_.buffer && drawCursor_.buffer && drawRanges_.buffer && drawCommands_.buffer) {
            Bind(prepareSet_, {&prepareFrame_, &points_, &masks_, &disks_, &binCounts_, &binCursor_, &tileDisks_,
                               &energy_, &drawCounts_, &drawOffsets_, &drawList_, &drawRanges_, &drawCommands_});
            Bind(sortSet_, {&offsets_, &tileDisks_});
            Bind(drawScanSet_, {&drawCounts_, &drawOffsets_, &drawCursor_, &drawScanBlocks_});
        }
    }
    MemoryUse DiskMemory() const { return devicePrepare_ ? MemoryUse::Device : MemoryUse::Upload; }
    void EnsureDisks(std::size_t count) {
        Grow(disks_, std::max<std::size_t>(count, 1), sizeof(GpuDisk), DiskMemory(), "prepared disks");
    }
    void EnsureTileDisks(std::size_t count) {
        Grow(tileDisks_, std::max<std::size_t>(count, 1), sizeof(uint32_t), DiskMemory(), "tile bins");
    }
    void EnsurePoints(std::size_t count) {
        const std::size_t energies = PrepareGroupCount(std::max<std::size_t>(count, 1)) * kChannels;
        Grow(energyHost_, energies, sizeof(double), MemoryUse::Readback, "workgroups' energies");
        Grow(energy_, energies, sizeof(double), MemoryUse::Device, "workgroups' energies");
        // The mesh path's: a count, offset and cursor per slot and workgroup, a place per point
        // (a word each for the compute splat, which binds them unused).
        const bool mesh = options_.render.splat == SplatPath::Mesh;
        const std::size_t drawCounts = mesh ? PrepareGroupCount(std::max<std::size_t>(count, 1)) * planeSlots_ : 1;
        Grow(drawCounts_, drawCounts, sizeof(uint32_t), MemoryUse::Device, "draw-list counts");
        Grow(drawOffsets_, drawCounts + 1, sizeof(uint32_t), MemoryUse::Device, "draw-list counts");
        Grow(drawList_, mesh ? std::max<std::size_t>(count, 1) : 1, sizeof(uint32_t), MemoryUse::Device, "draw lists");
        Grow(drawCursor_, drawCounts, sizeof(uint32_t), MemoryUse::Device, "draw-list counts");
        // The mesh path's draws (prepare.comp pass 3): a range and an indirect command each.
        const std::size_t draws = mesh ? planeSlots_ * DrawChunks(std::max<std::size_t>(count, 1), MeshDrawDisks()) : 1;
        Grow(drawRanges_, draws, 2 * sizeof(uint32_t), MemoryUse::Device, "mesh draws");
        Grow(drawCommands_, draws, sizeof(VkDrawMeshTasksIndirectCommandEXT), MemoryUse::Device, "mesh draws",
             kStorage | VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT);
        Grow(points_, std::max<std::size_t>(count, 1), sizeof(GpuProjectedPoint), MemoryUse::Upload, "points");
        Grow(masks_, std::max<std::size_t>((count + 1) / 2, 1), sizeof(uint32_t), MemoryUse::Upload, "masks");
    }
    // prepare.comp's launch over n points: rows of launchWidth points, a workgroup of
    // HOLO_PREPARE_GROUP points each (launchWidth is a multiple of it wherever there are rows).
    static uint32_t PrepareLaunchWidth(std::size_t n) {
        return uint32_t(std::min<std::size_t>(std::max<std::size_t>(n, 1), 65535u * HOLO_PREPARE_GROUP));
    }
    // The mesh path's draws a slot for n points (a slot's list holds at most n disks), of at
    // most `disks` each.
    static uint32_t DrawChunks(std::size_t n, uint32_t disks) {
        return uint32_t(std::max<std::size_t>(1, (n + disks - 1) / disks));
    }
    static std::size_t PrepareGroupCount(std::size_t n) {
        const std::size_t width = PrepareLaunchWidth(n);
        return (width + HOLO_PREPARE_GROUP - 1) / HOLO_PREPARE_GROUP * ((n + width - 1) / width);
    }

    void EnsureFieldReadback() {
        if (fieldReadback_.buffer) return;
        fieldReadback_ = context_.CreateBuffer(VkDeviceSize(kChannels) * slmPixels_ * sizeof(Complex), kStorage,
                                               MemoryUse::Readback);
    }

    // One copy region per SLM row and channel: the window out of each channel's plane of `view`.
    std::vector<VkBufferCopy> FieldRegions(const OutputView& view) const {
        std::vector<VkBufferCopy> regions;
        for (int c = 0; c < kChannels; ++c)
            for (int j = 0; j < layout_.slmHeight; ++j) {
                const std::size_t source = std::size_t(c) * view.stride +
                                           std::size_t(j + view.y) * std::size_t(view.width) + std::size_t(view.x);
                const std::size_t target = std::size_t(c) * slmPixels_ + std::size_t(j) * std::size_t(layout_.slmWidth);
                regions.push_back({source * sizeof(Complex), target * sizeof(Complex),
                                   VkDeviceSize(layout_.slmWidth) * sizeof(Complex)});
            }
        return regions;
    }

    const RunOptions options_;
    const WrpLayout wrpLayout_;  // the WRP grid with its guard band
    const std::array<Lut, kChannels> luts_;
    VulkanContext& context_;
    std::array<DiskOptics, kChannels> optics_;

    // The recording planes and the sizes that follow from them (Configure).
    RecordingPlanes planes_;
    WrpLayout layout_;  // wrpLayout_, or the SLM's for K = 0
    int width_ = 0, height_ = 0, tilesX_ = 0, tileCount_ = 0;
    std::size_t planePixels_ = 0, planeSlots_ = 0, slmPixels_ = 0, fftPixels_ = 0;
    uint32_t words_ = 0;
    bool linear_ = false;
    PaddedLayout fftLayout_;

    // Device resources (Create, Destroy).
    bool created_ = false;
    // wrp_: the planes, plane k of channel c at slot 3 k + c; work_, sum_: the linear padding's
    // grid and spectrum sum; total_: the accumulation (refine), made at its first use.
    // peak_: double-phase coding's largest squared amplitude of each channel (encode.comp).
    VulkanBuffer wrp_, work_, sum_, total_, transfer_, lut_, levels_, peak_, offsets_, fragments_, disks_, tileDisks_,
        fieldReadback_;
    std::array<OutputView, 2> views_;
    VkDescriptorPool descriptorPool_ = VK_NULL_HANDLE;
    // The preparation on the device (PrepareDevice): the points and masks uploaded, the bin
    // counts, cursors and the scan's block sums, the frame's constants, the two totals read back.
    bool devicePrepare_ = false, binOnDevice_ = false;
    VulkanBuffer points_, masks_, binCounts_, binCursor_, scanBlocks_, prepareFrame_, prepareTotals_;
    // The preparation's energies per workgroup and channel (prepare.comp), and their host twin;
    // their sum, the colour balance of the last Splat prepared on the device (WrpEnergy).
    VulkanBuffer energy_, energyHost_;
    // The mesh path's draw lists made by the device's preparation (prepare.comp): the drawn
    // points per slot and workgroup, their scan (with the scan's cursors and block sums), the
    // lists, their draws' ranges and indirect commands (pass 3), drawChunks_ a slot; the
    // scan's set (drawScanSet_).
    VulkanBuffer drawCounts_, drawOffsets_, drawList_, drawCursor_, drawScanBlocks_, drawRanges_, drawCommands_;
    uint32_t drawChunks_ = 1;
    VkDescriptorSet drawScanSet_ = VK_NULL_HANDLE;
    std::array<double, kChannels> deviceEnergy_{};
    bool energyOnDevice_ = false;
    // prepareDeviceSet_: pass 0 on the points the device's projection left (UseDevicePoints).
    VkDescriptorSet prepareSet_ = VK_NULL_HANDLE, scanSet_ = VK_NULL_HANDLE, sortSet_ = VK_NULL_HANDLE,
                    prepareDeviceSet_ = VK_NULL_HANDLE;
    DevicePoints devicePoints_;  // UseDevicePoints, for the next Splat
    std::size_t uploadedPoints_ = 0;  // by the last Splat (timings.json splat_points_uploaded)
    // GpuPrepareFrame::hasMasks.
    static constexpr uint32_t kNoMasks = 0, kMasksHalves = 1, kMasksWords = 2;
    CommandSlot prepareSlot_;
    uint32_t prepareGroups_[2] = {1, 1};
    double prepareMs_ = 0.0;  // the preparation's own submission (0 when joined)
    // The last preparation's points, its workgroups, the set pass 0 reads them through; the
    // bins' bound pass 1 and the scan keep to (GpuPrepareFrame::binCapacity).
    std::size_t preparePoints_ = 0, prepareWorkgroups_ = 0;
    VkDescriptorSet preparePointsSet_ = VK_NULL_HANDLE;
    uint32_t binCapacity_ = ~0u;
    // joined_: the frame being recorded or in flight prepares in its own command buffer (no
    // wait before the splat); joinedEncoded_: the last Encode's frame did (EncodedWrpEnergy);
    // binsMeasured_: a frame on these planes sized the bins' buffer; readsFramePoints_: the
    // preparation reads the rays' buffers; nextAccumulates_: NextSplatAccumulates was called.
    bool joined_ = false, joinedEncoded_ = false, binsMeasured_ = false, readsFramePoints_ = false,
         nextAccumulates_ = false;
    // The rays' points' count where it is still the device's (DeviceFramePoints::countBuffer).
    VkBuffer pointsCount_ = VK_NULL_HANDLE;
    VkDeviceSize pointsCountOffset_ = 0;
    int64_t prepareWaits_ = 0;  // the host's waits for the preparation this frame (timings.json)
    static constexpr uint32_t kScanBlock = 2048;  // scan.comp's values per workgroup and blocks at most
    VkDescriptorSet splatSet_ = VK_NULL_HANDLE, multiplySet_ = VK_NULL_HANDLE, encodeSet_ = VK_NULL_HANDLE,
                    sumSet_ = VK_NULL_HANDLE, embedSet_ = VK_NULL_HANDLE, accumulateSet_ = VK_NULL_HANDLE,
                    encodePaddedSet_ = VK_NULL_HANDLE;
    CommandSlot slot_;
    std::unique_ptr<VulkanFft> forward_, inverse_;
    std::string fftCacheFolder_;  // VkFFT's kernels on disk: this run's propagate.cache_dir
    bool diskCacheReported_ = false;
    std::unique_ptr<MeshSplat> mesh_;  // render.splat = "mesh"
    bool recording_ = false, propagated_ = false, splatMarked_ = false, submitted_ = false, readFields_ = false;
    KernelStats* pendingKernel_ = nullptr;

    // Host scratch, reused across frames.
    std::vector<PreparedDisk> prepared_;
    std::vector<uint32_t> planeOf_, cursor_;
    std::vector<uint32_t> meshSlot_;  // the mesh path's: planeOf_, or kNotDrawn for disks no tile has
    static constexpr uint32_t kNotDrawn = ~0u;
};

}  // namespace

std::string VulkanProblem() {
    try {
        VulkanContext::Shared();
        return "";
    } catch (const InputError& e) {
        return e.what();
    }
}

std::string VulkanMeshProblem() {
    const std::string problem = VulkanProblem();
    return problem.empty() ? VulkanContext::Shared().MeshShaderProblem() : problem;
}

std::string VulkanDevicePrepareProblem() {
    const std::string problem = VulkanProblem();
    if (!problem.empty()) return problem;
    const VulkanContext& context = VulkanContext::Shared();
    return context.HasInt64() ? std::string() : context.DeviceName() + " lacks shaderInt64";
}

bool VulkanDeviceIsCpu() { return VulkanProblem().empty() && VulkanContext::Shared().IsCpuDevice(); }

std::unique_ptr<FrameBackend> MakeVulkanFrameBackend(const RunOptions& options, const WrpLayout& layout,
                                                     const std::array<Lut, kChannels>& luts) {
    SetVulkanCacheRoot(options.propagate.cacheDir);  // before the context is made or used
    SetVulkanDevice(options.render.device);
    return std::make_unique<VulkanFrameBackend>(options, layout, luts);
}

}  // namespace holo
