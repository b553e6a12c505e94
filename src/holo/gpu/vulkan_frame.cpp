#include "holo/gpu/vulkan_frame.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <vector>

#include "holo/encode/double_phase.h"
#include "holo/encode/phase.h"
#include "holo/gpu/gpu_disk.h"
#include "holo/gpu/vulkan_context.h"
#include "holo/gpu/vulkan_fft.h"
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
};
static_assert(sizeof(EncodePush) == 32);

// Timestamps: before the splat, after it, after propagation, after encoding.
enum Timestamp : uint32_t { kStart, kSplatDone, kPropagateDone, kEncodeDone, kTimestamps };

// Grid pixel range [first, last] covered by [centre - radius, centre + radius], clipped to
// [0, size); false when empty. As splat/pointfield.cpp's, so the bins are the CPU's.
bool PixelRange(double centre, double radius, int size, int& first, int& last) {
    const double lo = std::ceil(centre - radius), hi = std::floor(centre + radius);
    if (!(hi >= 0.0) || !(lo <= size - 1.0) || lo > hi) return false;
    first = int(std::max(lo, 0.0));
    last = int(std::min(hi, size - 1.0));
    return true;
}

// Calls visit(tile) for each tile with a pixel of the disk's bounding box whose nearest pixel
// is within the disk (splat/pointfield.cpp ForEachTile).
template <class Visit>
void ForEachTile(const PreparedDisk& disk, int gridWidth, int gridHeight, int tilesX, Visit&& visit) {
    if (disk.segmentMask == 0) return;
    int i0, i1, j0, j1;
    if (!PixelRange(disk.column, disk.radius, gridWidth, i0, i1)) return;
    if (!PixelRange(disk.row, disk.radius, gridHeight, j0, j1)) return;
    for (int ty = j0 / kTile; ty <= j1 / kTile; ++ty) {
        const int rowLo = ty * kTile, rowHi = std::min(gridHeight, rowLo + kTile) - 1;
        const double dy = disk.row - std::clamp(disk.row, double(rowLo), double(rowHi));
        for (int tx = i0 / kTile; tx <= i1 / kTile; ++tx) {
            const int colLo = tx * kTile, colHi = std::min(gridWidth, colLo + kTile) - 1;
            const double dx = disk.column - std::clamp(disk.column, double(colLo), double(colHi));
            if (dx * dx + dy * dy <= disk.radiusSquared) visit(ty * tilesX + tx);
        }
    }
}

GpuDisk ToGpu(const PreparedDisk& d) {
    GpuDisk g{};
    g.column = d.column;
    g.row = d.row;
    g.radiusSquared = d.radiusSquared;
    g.baseTurns = d.baseTurns;
    for (int n = 0; n < kMaxPhaseTerms; ++n) g.phase[n] = d.phase[n];
    for (int n = 0; n < kAmplitudeTerms; ++n) g.amplitude[n] = d.amplitude[n];
    // As psf.h RowConstantsAt rounds them.
    g.depthPixels = float(d.depthPixels);
    g.depthSquared = float(d.depthPixels * d.depthPixels);
    g.pitchTurns = float(d.pitchTurns);
    g.phaseTerms = d.phaseTerms;
    g.flags = uint32_t(d.segmentMask) | (d.inverseR ? HOLO_DISK_INVERSE_R : 0u);
    return g;
}

void Barrier(VkCommandBuffer commands) {
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
    barrier.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT;
    vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &barrier, 0,
                         nullptr, 0, nullptr);
}

class VulkanFrameBackend final : public FrameBackend {
  public:
    VulkanFrameBackend(const RunOptions& options, const WrpLayout& layout, const std::array<Lut, kChannels>& luts)
        : options_(options), layout_(layout), luts_(luts), context_(VulkanContext::Shared()) {
        for (int c = 0; c < kChannels; ++c) optics_[c] = MakeDiskOptics(FieldSettings(options, c));
        width_ = layout.grid.width;
        height_ = layout.grid.height;
        planePixels_ = std::size_t(width_) * std::size_t(height_);
        tilesX_ = (width_ + kTile - 1) / kTile;
        tileCount_ = tilesX_ * ((height_ + kTile - 1) / kTile);
        slmPixels_ = std::size_t(layout.slmWidth) * std::size_t(layout.slmHeight);
        words_ = uint32_t((slmPixels_ + 3) / 4);
        // One workgroup per tile and channel: Vulkan guarantees 65535 workgroups along x.
        if (tileCount_ > 65535 || kChannels * planePixels_ >= (std::size_t(1) << 31))
            ThrowInput("render.backend = \"vulkan\": the WRP grid {} x {} is too large for the Vulkan backend "
                       "(at most 65535 tiles of {} x {} pixels)",
                       width_, height_, kTile, kTile);
        try {
            Create();
        } catch (...) {
            Destroy();
            throw;
        }
    }

    ~VulkanFrameBackend() override { Destroy(); }

    void Splat(const HologramPoints& points, const uint16_t* masks, KernelStats& kernel) override {
        const std::size_t n = points.size();
        // The checks of splat/pointfield.cpp SelectPoints, with its messages.
        for (std::size_t i = 0; i < n; ++i) {
            if (!std::isfinite(points.x[i]) || !std::isfinite(points.y[i]))
                ThrowInput("point {}: position ({}, {}) must be finite", i, points.x[i], points.y[i]);
            if (!(points.depth[i] >= 0.0) || !std::isfinite(points.depth[i]))
                ThrowInput("point {}: depth {} must be zero or positive (metres behind the WRP)", i, points.depth[i]);
            if (!std::isfinite(points.amplitude[i]) || !std::isfinite(points.phase[i]))
                ThrowInput("point {}: amplitude {} and phase {} must be finite", i, points.amplitude[i],
                           points.phase[i]);
            HOLO_CHECK(points.channel[i] < kChannels);
        }
        // Prepare on the host, the CPU's own PrepareDisk: whatever it computes per point
        // reaches the shader unchanged.
        prepared_.resize(n);
        EnsureDisks(n);
        auto* gpuDisks = static_cast<GpuDisk*>(disks_.mapped);
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 1024), [&](const auto& range) {
            for (std::size_t i = range.begin(); i != range.end(); ++i) {
                const int c = points.channel[i];
                prepared_[i] = PrepareDisk(optics_[c], layout_.grid, points.x[i], points.y[i], points.depth[i],
                                           points.amplitude[i], points.phase[i], masks ? masks[i] : kAllSegments);
                gpuDisks[i] = ToGpu(prepared_[i]);
            }
        });
        // Bin: a counting sort by (channel, tile), disks in point order within a bin.
        const std::size_t bins = std::size_t(kChannels) * std::size_t(tileCount_);
        auto* offsets = static_cast<uint32_t*>(offsets_.mapped);
        std::fill(offsets, offsets + bins + 1, 0u);
        uint64_t binnedPoints = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t base = std::size_t(points.channel[i]) * std::size_t(tileCount_);
            bool any = false;
            ForEachTile(prepared_[i], width_, height_, tilesX_, [&](int tile) {
                ++offsets[base + std::size_t(tile) + 1];
                any = true;
            });
            binnedPoints += any;
        }
        for (std::size_t b = 0; b < bins; ++b) offsets[b + 1] += offsets[b];
        EnsureTileDisks(offsets[bins]);
        cursor_.assign(offsets, offsets + bins);
        auto* tileDisks = static_cast<uint32_t*>(tileDisks_.mapped);
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t base = std::size_t(points.channel[i]) * std::size_t(tileCount_);
            ForEachTile(prepared_[i], width_, height_, tilesX_,
                        [&](int tile) { tileDisks[cursor_[base + std::size_t(tile)]++] = uint32_t(i); });
        }
        kernel.points += binnedPoints;
        kernel.diskTiles += offsets[bins];

        // Record: every tile of every channel is written (so no clear), binned or not.
        CheckVulkan(vkResetCommandBuffer(commands_, 0), "vkResetCommandBuffer");
        VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
        begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
        CheckVulkan(vkBeginCommandBuffer(commands_, &begin), "vkBeginCommandBuffer");
        if (queries_) {
            vkCmdResetQueryPool(commands_, queries_, 0, kTimestamps);
            vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, queries_, kStart);
        }
        const ComputeKernel& splat = context_.SplatKernel();
        vkCmdBindPipeline(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, splat.pipeline);
        vkCmdBindDescriptorSets(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, splat.layout, 0, 1, &splatSet_, 0, nullptr);
        const SplatPush push{width_,
                             height_,
                             tilesX_,
                             tileCount_,
                             options_.hologram.trig == TrigMode::Fast ? 1 : 0,
                             uint32_t(planePixels_),
                             kCotEighthPi,
                             kCotQuarterPi,
                             kCotThreeEighthsPi};
        vkCmdPushConstants(commands_, splat.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
        vkCmdDispatch(commands_, uint32_t(tileCount_), kChannels, 1);
        if (queries_) vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, kSplatDone);
        Barrier(commands_);
        recording_ = true;
        propagated_ = false;
    }

    void Propagate() override {
        HOLO_CHECK(recording_);
        // DESIGN.md: the SLM field is the WRP field propagated by -z_w.
        fft_->Record(commands_, false);
        Barrier(commands_);
        const ComputeKernel& multiply = context_.MultiplyKernel();
        vkCmdBindPipeline(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, multiply.pipeline);
        vkCmdBindDescriptorSets(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, multiply.layout, 0, 1, &multiplySet_, 0,
                                nullptr);
        const uint32_t count = uint32_t(kChannels * planePixels_);
        vkCmdPushConstants(commands_, multiply.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(count), &count);
        vkCmdDispatch(commands_, std::min<uint32_t>((count + 255) / 256, 16384), 1, 1);
        Barrier(commands_);
        fft_->Record(commands_, true);
        if (queries_) vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, kPropagateDone);
        Barrier(commands_);
        propagated_ = true;
    }

    void Encode(std::array<std::vector<uint8_t>, kChannels>& levels, std::array<ComplexPlane, kChannels>* fields,
                Stats& stats) override {
        HOLO_CHECK(recording_);
        recording_ = false;
        const bool doublePhase = options_.encode.doublePhase;
        const bool readFields = fields || doublePhase;
        // Without Propagate() (holo field --no-propagate) the propagation took no time.
        if (queries_ && !propagated_)
            vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, queries_, kPropagateDone);
        if (!doublePhase) {
            const ComputeKernel& encode = context_.EncodeKernel();
            vkCmdBindPipeline(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, encode.pipeline);
            vkCmdBindDescriptorSets(commands_, VK_PIPELINE_BIND_POINT_COMPUTE, encode.layout, 0, 1, &encodeSet_, 0,
                                    nullptr);
            const EncodePush push{width_,           uint32_t(planePixels_), layout_.windowX, layout_.windowY,
                                  layout_.slmWidth, layout_.slmHeight,      words_,          detail::kBinsPerRadian};
            vkCmdPushConstants(commands_, encode.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, sizeof(push), &push);
            vkCmdDispatch(commands_, std::min<uint32_t>((words_ + 255) / 256, 4096), kChannels, 1);
        }
        if (readFields) {
            EnsureFieldReadback();
            vkCmdCopyBuffer(commands_, wrp_.buffer, fieldReadback_.buffer, uint32_t(fieldRegions_.size()),
                            fieldRegions_.data());
        }
        if (queries_) vkCmdWriteTimestamp(commands_, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, queries_, kEncodeDone);
        VkMemoryBarrier toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        toHost.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_WRITE_BIT;
        toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        vkCmdPipelineBarrier(commands_, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT,
                             VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &toHost, 0, nullptr, 0, nullptr);
        CheckVulkan(vkEndCommandBuffer(commands_), "vkEndCommandBuffer");
        {
            std::lock_guard<std::mutex> guard(context_.QueueMutex());
            VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
            submit.commandBufferCount = 1;
            submit.pCommandBuffers = &commands_;
            CheckVulkan(vkQueueSubmit(context_.Queue(), 1, &submit, fence_), "vkQueueSubmit");
        }
        CheckVulkan(vkWaitForFences(context_.Device(), 1, &fence_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
        CheckVulkan(vkResetFences(context_.Device(), 1, &fence_), "vkResetFences");
        // Non-coherent readback memory would need vkInvalidateMappedMemoryRanges; CreateBuffer
        // asks for coherent memory.

        // Read back: the levels are packed four to a uint32 in pixel order, which in memory
        // (little-endian) is the byte order of the levels themselves.
        std::array<ComplexPlane, kChannels> slm;
        if (readFields) {
            const auto* values = static_cast<const Complex*>(fieldReadback_.mapped);
            for (int c = 0; c < kChannels; ++c) {
                slm[c] = ComplexPlane(layout_.slmWidth, layout_.slmHeight);
                std::memcpy(slm[c].data.data(), values + std::size_t(c) * slmPixels_, slmPixels_ * sizeof(Complex));
            }
        }
        const auto* packed = static_cast<const uint8_t*>(levels_.mapped);
        for (int c = 0; c < kChannels; ++c) {
            if (doublePhase) {
                levels[c] = EncodeDoublePhase(slm[c], luts_[c]);  // on the host (docs/gpu.md)
                continue;
            }
            levels[c].resize(slmPixels_);
            std::memcpy(levels[c].data(), packed + std::size_t(c) * words_ * 4, slmPixels_);
        }
        if (fields) *fields = std::move(slm);

        if (queries_) {
            uint64_t ticks[kTimestamps];
            CheckVulkan(vkGetQueryPoolResults(context_.Device(), queries_, 0, kTimestamps, sizeof(ticks), ticks,
                                              sizeof(uint64_t), VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
                        "vkGetQueryPoolResults");
            const double msPerTick = double(context_.TimestampPeriodNs()) * 1e-6;
            auto span = [&](int a, int b) { return double(ticks[b] - ticks[a]) * msPerTick; };
            stats.AddTime("gpu_splat", span(kStart, kSplatDone));
            stats.AddTime("gpu_propagate", span(kSplatDone, kPropagateDone));
            stats.AddTime("gpu_encode", span(kPropagateDone, kEncodeDone));
            stats.AddTime("gpu_total", span(kStart, kEncodeDone));
        }
        stats.labels["device"] = context_.DeviceName();
    }

  private:
    static constexpr VkBufferUsageFlags kStorage =
        VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_SRC_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT;

    void Create() {
        VkDevice device = context_.Device();
        const VkDeviceSize planesBytes = VkDeviceSize(kChannels) * planePixels_ * sizeof(Complex);
        wrp_ = context_.CreateBuffer(planesBytes, kStorage, MemoryUse::Device);
        transfer_ = context_.CreateBuffer(planesBytes, kStorage, MemoryUse::Device);
        // The transfer functions: the CPU's BuildTransferFunction, in double, uploaded once.
        {
            VulkanBuffer staging = context_.CreateBuffer(planesBytes, kStorage, MemoryUse::Upload);
            auto* values = static_cast<Complex*>(staging.mapped);
            for (int c = 0; c < kChannels; ++c) {
                TransferSpec spec{options_.slm.wavelengths[c], -options_.hologram.wrpDistance, options_.slm.pitch,
                                  width_, height_, std::nullopt, BandLimit::Matsushima};
                BuildTransferFunction(spec, values + std::size_t(c) * planePixels_);
            }
            try {
                context_.SubmitAndWait([&](VkCommandBuffer commands) {
                    VkBufferCopy region{0, 0, planesBytes};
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
        offsets_ = context_.CreateBuffer((VkDeviceSize(kChannels) * tileCount_ + 1) * sizeof(uint32_t), kStorage,
                                         MemoryUse::Upload);

        VkDescriptorPoolSize poolSize{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 9};
        VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
        poolInfo.maxSets = 3;
        poolInfo.poolSizeCount = 1;
        poolInfo.pPoolSizes = &poolSize;
        CheckVulkan(vkCreateDescriptorPool(device, &poolInfo, nullptr, &descriptorPool_), "vkCreateDescriptorPool");
        VkDescriptorSetLayout layouts[3] = {context_.SplatKernel().setLayout, context_.MultiplyKernel().setLayout,
                                            context_.EncodeKernel().setLayout};
        VkDescriptorSetAllocateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
        setInfo.descriptorPool = descriptorPool_;
        setInfo.descriptorSetCount = 3;
        setInfo.pSetLayouts = layouts;
        VkDescriptorSet sets[3];
        CheckVulkan(vkAllocateDescriptorSets(device, &setInfo, sets), "vkAllocateDescriptorSets");
        splatSet_ = sets[0];
        multiplySet_ = sets[1];
        encodeSet_ = sets[2];
        EnsureDisks(1024);
        EnsureTileDisks(4096);
        Bind(multiplySet_, {&wrp_, &transfer_});
        Bind(encodeSet_, {&wrp_, &lut_, &levels_});

        VkCommandPoolCreateInfo commandPoolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
        commandPoolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        commandPoolInfo.queueFamilyIndex = context_.QueueFamily();
        CheckVulkan(vkCreateCommandPool(device, &commandPoolInfo, nullptr, &commandPool_), "vkCreateCommandPool");
        VkCommandBufferAllocateInfo commandInfo{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
        commandInfo.commandPool = commandPool_;
        commandInfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        commandInfo.commandBufferCount = 1;
        CheckVulkan(vkAllocateCommandBuffers(device, &commandInfo, &commands_), "vkAllocateCommandBuffers");
        VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
        CheckVulkan(vkCreateFence(device, &fenceInfo, nullptr, &fence_), "vkCreateFence");
        if (context_.HasTimestamps()) {
            VkQueryPoolCreateInfo queryInfo{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
            queryInfo.queryType = VK_QUERY_TYPE_TIMESTAMP;
            queryInfo.queryCount = kTimestamps;
            CheckVulkan(vkCreateQueryPool(device, &queryInfo, nullptr, &queries_), "vkCreateQueryPool");
        }
        fft_ = std::make_unique<VulkanFft>(context_, width_, height_, kChannels, &wrp_.buffer, planesBytes);
    }

    void Destroy() {
        VkDevice device = context_.Device();
        fft_.reset();
        if (queries_) vkDestroyQueryPool(device, queries_, nullptr);
        if (fence_) vkDestroyFence(device, fence_, nullptr);
        if (commandPool_) vkDestroyCommandPool(device, commandPool_, nullptr);  // frees commands_
        if (descriptorPool_) vkDestroyDescriptorPool(device, descriptorPool_, nullptr);
        for (VulkanBuffer* b : {&wrp_, &transfer_, &lut_, &levels_, &offsets_, &disks_, &tileDisks_, &fieldReadback_})
            context_.DestroyBuffer(*b);
        queries_ = VK_NULL_HANDLE;
        fence_ = VK_NULL_HANDLE;
        commandPool_ = VK_NULL_HANDLE;
        descriptorPool_ = VK_NULL_HANDLE;
    }

    void Bind(VkDescriptorSet set, std::initializer_list<const VulkanBuffer*> buffers) {
        std::vector<VkDescriptorBufferInfo> infos;
        for (const VulkanBuffer* b : buffers) infos.push_back({b->buffer, 0, VK_WHOLE_SIZE});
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

    // Grows a per-frame upload buffer to hold `count` items (doubling, so that frames of a
    // steady size allocate nothing); the splat's descriptor set follows.
    void Grow(VulkanBuffer& buffer, std::size_t count, std::size_t itemBytes) {
        if (buffer.buffer && buffer.size >= count * itemBytes) return;
        std::size_t capacity = buffer.buffer ? buffer.size / itemBytes : 1024;
        while (capacity < count) capacity *= 2;
        context_.DestroyBuffer(buffer);  // no frame in flight: Encode() waited for it
        buffer = context_.CreateBuffer(VkDeviceSize(capacity * itemBytes), kStorage, MemoryUse::Upload);
        if (disks_.buffer && tileDisks_.buffer) Bind(splatSet_, {&disks_, &offsets_, &tileDisks_, &wrp_});
    }
    void EnsureDisks(std::size_t count) { Grow(disks_, std::max<std::size_t>(count, 1), sizeof(GpuDisk)); }
    void EnsureTileDisks(std::size_t count) { Grow(tileDisks_, std::max<std::size_t>(count, 1), sizeof(uint32_t)); }

    void EnsureFieldReadback() {
        if (fieldReadback_.buffer) return;
        fieldReadback_ = context_.CreateBuffer(VkDeviceSize(kChannels) * slmPixels_ * sizeof(Complex), kStorage,
                                               MemoryUse::Readback);
        // One copy region per SLM row and channel: the window out of each WRP plane.
        for (int c = 0; c < kChannels; ++c)
            for (int j = 0; j < layout_.slmHeight; ++j) {
                const std::size_t source = std::size_t(c) * planePixels_ +
                                           std::size_t(j + layout_.windowY) * std::size_t(width_) +
                                           std::size_t(layout_.windowX);
                const std::size_t target = std::size_t(c) * slmPixels_ + std::size_t(j) * std::size_t(layout_.slmWidth);
                fieldRegions_.push_back({source * sizeof(Complex), target * sizeof(Complex),
                                         VkDeviceSize(layout_.slmWidth) * sizeof(Complex)});
            }
    }

    const RunOptions options_;
    const WrpLayout layout_;
    const std::array<Lut, kChannels> luts_;
    VulkanContext& context_;
    std::array<DiskOptics, kChannels> optics_;
    int width_ = 0, height_ = 0, tilesX_ = 0, tileCount_ = 0;
    std::size_t planePixels_ = 0, slmPixels_ = 0;
    uint32_t words_ = 0;

    VulkanBuffer wrp_, transfer_, lut_, levels_, offsets_, disks_, tileDisks_, fieldReadback_;
    std::vector<VkBufferCopy> fieldRegions_;
    VkDescriptorPool descriptorPool_ = VK_NULL_HANDLE;
    VkDescriptorSet splatSet_ = VK_NULL_HANDLE, multiplySet_ = VK_NULL_HANDLE, encodeSet_ = VK_NULL_HANDLE;
    VkCommandPool commandPool_ = VK_NULL_HANDLE;
    VkCommandBuffer commands_ = VK_NULL_HANDLE;
    VkFence fence_ = VK_NULL_HANDLE;
    VkQueryPool queries_ = VK_NULL_HANDLE;
    std::unique_ptr<VulkanFft> fft_;
    bool recording_ = false, propagated_ = false;

    // Host scratch, reused across frames.
    std::vector<PreparedDisk> prepared_;
    std::vector<uint32_t> cursor_;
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

std::unique_ptr<FrameBackend> MakeVulkanFrameBackend(const RunOptions& options, const WrpLayout& layout,
                                                     const std::array<Lut, kChannels>& luts) {
    return std::make_unique<VulkanFrameBackend>(options, layout, luts);
}

}  // namespace holo
