// The occlusion rays on the Vulkan device (device_rays.h): the points' positions, culling
// normals and channels are packed on the host (GpuOcclusionPoint), one ray-tracing dispatch
// casts the 16 rays of each point (shaders/occlusion.rgen) against VulkanAccel's top level,
// and the masks are read back.
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "holo/gpu/device_rays.h"
#include "holo/gpu/gpu_rays.h"
#include "holo/gpu/vulkan_accel.h"
#include "holo/gpu/vulkan_context.h"
#include "holo/util/error.h"
#include "holo/util/random.h"

namespace holo {
namespace {

constexpr uint32_t kLaunchWidth = 16384;
constexpr VkBufferUsageFlags kStorage = VK_BUFFER_USAGE_STORAGE_BUFFER_BIT;

class VulkanOcclusion final : public DeviceOcclusion {
  public:
    VulkanOcclusion(VulkanContext& context, const Scene& scene)
        : context_(context), kernel_(context.OcclusionKernel()), accel_(context, scene) {
        try {
            Create();
        } catch (...) {
            Destroy();
            throw;
        }
    }
    ~VulkanOcclusion() override { Destroy(); }

    OcclusionStats SegmentMasks(const Camera& camera, const ScenePoints& points, const uint8_t* channels,
                                const OcclusionSettings& settings, std::vector<uint16_t>& masks,
                                Stats* stats) override {
        const std::size_t n = points.size();
        masks.assign(n, kAllSegments);
        if (n == 0) return {};
        if (n >= (std::size_t(1) << 32) / kDiskSegments)
            ThrowInput("render.rays = \"gpu\": {} points are more than the GPU's occlusion rays take", n);
        Grow(n);
        auto* packed = static_cast<GpuOcclusionPoint*>(points_.mapped);
        const bool geometric = points.geometricNormal[0].size() == n;
        tbb::parallel_for(tbb::blocked_range<std::size_t>(0, n, 4096), [&](const auto& range) {
            for (std::size_t p = range.begin(); p != range.end(); ++p) {
                GpuOcclusionPoint& g = packed[p];
                for (int k = 0; k < 3; ++k) g.position[k] = points.position[k][p];
                OcclusionNormal(points, p, geometric, g.normal[0], g.normal[1], g.normal[2]);
                g.channel = channels ? std::min<uint32_t>(channels[p], kChannels - 1) : 0u;
                g.padding = 0;
            }
        });
        GpuOcclusionFrame frame{};
        const Vec3 position = camera.position, right = camera.right, up = camera.up;
        const std::array<double, 3> cone = OcclusionCones(camera, settings);
        for (int k = 0; k < 3; ++k) {
            frame.cameraPosition[k] = position[k];
            frame.cameraRight[k] = right[k];
            frame.cameraUp[k] = up[k];
            frame.coneRadius[k] = cone[k];
        }
        frame.frameKey = RandomFrameKey(settings.seed, settings.frame);
        frame.purpose = uint64_t(RandomPurpose::Occlusion);
        frame.bias = settings.bias;
        frame.count = uint32_t(n);
        frame.launchWidth = uint32_t(std::min<std::size_t>(n, kLaunchWidth));
        std::memcpy(frame_.mapped, &frame, sizeof(frame));

        context_.BeginCommands(slot_);
        VkCommandBuffer commands = slot_.commands;
        if (slot_.queries) vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_TOP_OF_PIPE_BIT, slot_.queries, 0);
        vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_RAY_TRACING_KHR, kernel_.pipeline);
        vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_RAY_TRACING_KHR, kernel_.layout, 0, 1, &set_, 0,
                                nullptr);
        const uint32_t height = uint32_t((n + frame.launchWidth - 1) / frame.launchWidth);
        context_.Rt().cmdTraceRays(commands, &kernel_.raygen, &kernel_.miss, &kernel_.hit, &kernel_.callable,
                                   frame.launchWidth, height, 1);
        if (slot_.queries) vkCmdWriteTimestamp(commands, VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR, slot_.queries, 1);
        VkMemoryBarrier toHost{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        toHost.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
        toHost.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR, VK_PIPELINE_STAGE_HOST_BIT, 0, 1,
                             &toHost, 0, nullptr, 0, nullptr);
        context_.SubmitCommands(slot_);

        const auto* words = static_cast<const uint32_t*>(masks_.mapped);
        for (std::size_t p = 0; p < n; ++p) masks[p] = uint16_t(words[p]);
        if (slot_.queries && stats) stats->AddTime("gpu_occlusion", context_.TimestampMs(slot_, 0, 1));
        return CountOcclusion(masks);
    }

    void UpdateScene(const Scene& scene) override {
        accel_.Update(scene);
        BindSet();
    }

    std::string DeviceName() const override { return context_.DeviceName(); }

  private:
    void Create() {
        VkDevice device = context_.Device();
        frame_ = context_.CreateBuffer(sizeof(GpuOcclusionFrame), kStorage, MemoryUse::Upload);
        const VkDescriptorPoolSize sizes[2] = {{VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR, 1},
                                               {VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 3}};
        VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
        poolInfo.maxSets = 1;
        poolInfo.poolSizeCount = 2;
        poolInfo.pPoolSizes = sizes;
        CheckVulkan(vkCreateDescriptorPool(device, &poolInfo, nullptr, &pool_), "vkCreateDescriptorPool");
        VkDescriptorSetAllocateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
        setInfo.descriptorPool = pool_;
        setInfo.descriptorSetCount = 1;
        setInfo.pSetLayouts = &kernel_.setLayout;
        CheckVulkan(vkAllocateDescriptorSets(device, &setInfo, &set_), "vkAllocateDescriptorSets");
        Grow(1024);
        slot_ = context_.CreateCommandSlot(2);
    }

    void Destroy() {
        VkDevice device = context_.Device();
        context_.DestroyCommandSlot(slot_);
        if (pool_) vkDestroyDescriptorPool(device, pool_, nullptr);
        for (VulkanBuffer* b : {&frame_, &points_, &masks_}) context_.DestroyBuffer(*b);
        pool_ = VK_NULL_HANDLE;
    }

    // Per-frame buffers grow, doubling, to hold `count` points; steady frames allocate nothing.
    void Grow(std::size_t count) {
        if (points_.buffer && capacity_ >= count) return;
        std::size_t capacity = std::max<std::size_t>(capacity_, 1024);
        while (capacity < count) capacity *= 2;
        context_.DestroyBuffer(points_);  // no dispatch in flight: SegmentMasks waited for it
        context_.DestroyBuffer(masks_);
        points_ = context_.CreateBuffer(capacity * sizeof(GpuOcclusionPoint), kStorage, MemoryUse::Upload);
        masks_ = context_.CreateBuffer(capacity * sizeof(uint32_t), kStorage, MemoryUse::Readback);
        capacity_ = capacity;
        BindSet();
    }

    void BindSet() {
        VkAccelerationStructureKHR top = accel_.Top();
        VkWriteDescriptorSetAccelerationStructureKHR accelInfo{
            VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET_ACCELERATION_STRUCTURE_KHR};
        accelInfo.accelerationStructureCount = 1;
        accelInfo.pAccelerationStructures = &top;
        const VkDescriptorBufferInfo buffers[3] = {
            {frame_.buffer, 0, VK_WHOLE_SIZE}, {points_.buffer, 0, VK_WHOLE_SIZE}, {masks_.buffer, 0, VK_WHOLE_SIZE}};
        VkWriteDescriptorSet writes[4];
        for (int k = 0; k < 4; ++k) {
            writes[k] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
            writes[k].dstSet = set_;
            writes[k].dstBinding = uint32_t(k);
            writes[k].descriptorCount = 1;
            writes[k].descriptorType = k == 0 ? VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR
                                              : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
            if (k == 0) writes[k].pNext = &accelInfo;
            else writes[k].pBufferInfo = &buffers[k - 1];
        }
        vkUpdateDescriptorSets(context_.Device(), 4, writes, 0, nullptr);
    }

    VulkanContext& context_;
    const RayKernel& kernel_;
    VulkanAccel accel_;
    VulkanBuffer frame_, points_, masks_;
    std::size_t capacity_ = 0;
    VkDescriptorPool pool_ = VK_NULL_HANDLE;
    VkDescriptorSet set_ = VK_NULL_HANDLE;
    CommandSlot slot_;
};

}  // namespace

std::unique_ptr<DeviceOcclusion> MakeDeviceOcclusion(const Scene& scene, std::string& why) {
    VulkanContext* context = nullptr;
    try {
        context = &VulkanContext::Shared();
    } catch (const InputError& e) {
        why = e.what();
        return nullptr;
    }
    if (!context->HasRayTracing()) {
        why = fmt::format("the Vulkan device has no ray tracing: {}", context->RayTracingProblem());
        return nullptr;
    }
    return std::make_unique<VulkanOcclusion>(*context, scene);
}

}  // namespace holo
