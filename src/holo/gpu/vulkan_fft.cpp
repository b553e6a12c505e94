#include "holo/gpu/vulkan_fft.h"

#include <fmt/format.h>

#include <cstring>
#include <stdexcept>
#include <string>
#include <vector>

#include "holo/gpu/vulkan_context.h"
#include "holo/gpu/vulkan_disk_cache.h"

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
    VkPipelineCache pipelineCache = VK_NULL_HANDLE;
    std::vector<uint8_t> kernels;  // the compiled kernels read from disk, held while VkFFT plans
    VkBuffer* buffer = nullptr;
    uint64_t bytes = 0;
    bool initialised = false;
    bool loaded = false;
};

namespace {

// Everything VkFFT's generated kernels depend on: its version, the device and driver, the
// transform's shape and buffer size, and the settings holo leaves at VkFFT's defaults (complex
// float, C2C, in place, unnormalised inverse, both directions). Bump kKernelOptions when holo
// sets another VkFFT option.
constexpr int kKernelOptions = 1;

std::string PlanKey(const VulkanContext& context, int nx, int ny, int batches, VkDeviceSize bytes) {
    return fmt::format("vkfft {} device {} dim 2 size {} {} batches {} buffer {} c2c float in-place unnormalised "
                       "holo-options {}",
                       VkFFTGetVersion(), context.DeviceTag(), nx, ny, batches, bytes, kKernelOptions);
}

// Whether `kernels` is whole as VkFFT wrote it: its first word is its own length.
bool WholeKernelString(const std::vector<uint8_t>& kernels) {
    uint64_t stated = 0;
    if (kernels.size() < 5 * sizeof(uint64_t)) return false;
    std::memcpy(&stated, kernels.data(), sizeof(stated));
    return stated == kernels.size();
}

}  // namespace

VulkanFft::VulkanFft(VulkanContext& context, const std::string& cacheFolder, int nx, int ny, int batches,
                     VkBuffer* buffer, VkDeviceSize bytes)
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
    m.pipelineCache = context.PipelineCache();
    if (m.pipelineCache != VK_NULL_HANDLE) m.config.pipelineCache = &m.pipelineCache;
    // The kernels compiled by an earlier process (docs/gpu.md "Caches on disk"): a plan made
    // from them skips the GLSL generation and compilation; one that fails is planned anew.
    const std::string key = PlanKey(context, nx, ny, batches, bytes);
    const std::string path = VulkanCachePath(cacheFolder, "vkfft", key);
    // Planning submits to the shared queue and pool.
    std::lock_guard<std::mutex> guard(context.QueueMutex());
    VkFFTResult result = VKFFT_ERROR_EMPTY_applicationString;
    if (ReadVulkanCacheFile(path, key, m.kernels) && WholeKernelString(m.kernels)) {
        VkFFTConfiguration config = m.config;
        config.loadApplicationFromString = 1;
        config.loadApplicationString = m.kernels.data();
        result = initializeVkFFT(&m.app, config);
        m.loaded = result == VKFFT_SUCCESS;
        if (!m.loaded) m.app = {};  // VkFFT freed what it had made
    }
    m.kernels = {};
    if (!m.loaded) {
        VkFFTConfiguration config = m.config;
        config.saveApplicationToString = path.empty() ? 0 : 1;
        result = initializeVkFFT(&m.app, config);
        if (result == VKFFT_SUCCESS && m.app.saveApplicationString && m.app.applicationStringSize > 0)
            WriteVulkanCacheFile(path, key, m.app.saveApplicationString, m.app.applicationStringSize,
                                 context.DiskCacheBudget());
    }
    if (result != VKFFT_SUCCESS) {
        vkDestroyFence(m.device, m.fence, nullptr);
        throw std::runtime_error(fmt::format("VkFFT: planning {} x {} x {} failed (VkFFTResult {})", nx, ny, batches,
                                             int(result)));
    }
    m.initialised = true;
}

bool VulkanFft::LoadedFromDisk() const { return impl_->loaded; }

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
