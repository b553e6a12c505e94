#include "holo/gpu/vulkan_fft.h"

#include <fmt/format.h>

#include <stdexcept>

#include "holo/gpu/vulkan_context.h"

#define VKFFT_BACKEND 0
#include <vkFFT.h>

namespace holo {

struct VulkanFft::Impl {
    VkFFTApplication app{};
    VkFFTConfiguration config{};
    VkDevice device = VK_NULL_HANDLE;
    VkPhysicalDevice physical = VK_NULL_HANDLE;
    VkQueue queue = VK_NULL_HANDLE;
    VkCommandPool pool = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkBuffer* buffer = nullptr;
    uint64_t bytes = 0;
    bool initialised = false;
};

VulkanFft::VulkanFft(VulkanContext& context, int nx, int ny, int batches, VkBuffer* buffer, VkDeviceSize bytes)
    : impl_(std::make_unique<Impl>()) {
    Impl& m = *impl_;
    m.device = context.Device();
    m.physical = context.PhysicalDevice();
    m.queue = context.Queue();
    m.pool = context.CommandPool();
    m.buffer = buffer;
    m.bytes = bytes;
    VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
    CheckVulkan(vkCreateFence(m.device, &fenceInfo, nullptr, &m.fence), "vkCreateFence");
    m.config.FFTdim = 2;
    m.config.size[0] = uint64_t(nx);
    m.config.size[1] = uint64_t(ny);
    m.config.numberBatches = uint64_t(batches);
    m.config.device = &m.device;
    m.config.physicalDevice = &m.physical;
    m.config.queue = &m.queue;
    m.config.commandPool = &m.pool;
    m.config.fence = &m.fence;
    m.config.buffer = m.buffer;
    m.config.bufferSize = &m.bytes;
    // Planning submits to the shared queue and pool.
    std::lock_guard<std::mutex> guard(context.QueueMutex());
    const VkFFTResult result = initializeVkFFT(&m.app, m.config);
    if (result != VKFFT_SUCCESS) {
        vkDestroyFence(m.device, m.fence, nullptr);
        throw std::runtime_error(fmt::format("VkFFT: planning {} x {} x {} failed (VkFFTResult {})", nx, ny, batches,
                                             int(result)));
    }
    m.initialised = true;
}

VulkanFft::~VulkanFft() {
    if (impl_->initialised) deleteVkFFT(&impl_->app);
    if (impl_->fence) vkDestroyFence(impl_->device, impl_->fence, nullptr);
}

void VulkanFft::Record(VkCommandBuffer commands, bool inverse, VkBuffer* buffer) {
    VkFFTLaunchParams launch{};
    launch.commandBuffer = &commands;
    launch.buffer = buffer ? buffer : impl_->buffer;
    // VkFFT: -1 is the forward transform (exp(-j ...)), 1 the inverse.
    const VkFFTResult result = VkFFTAppend(&impl_->app, inverse ? 1 : -1, &launch);
    if (result != VKFFT_SUCCESS) throw std::runtime_error(fmt::format("VkFFT: recording failed (VkFFTResult {})", int(result)));
}

}  // namespace holo
