// VkFFT behind a small interface (its header-only library is large: one translation unit
// compiles it). Batched 2D complex float transforms in place on one buffer of `batches`
// planes of nx x ny, x fastest: the WRP layout. Forward is exp(-j ...) and the inverse is
// unnormalised, as FFTW's (propagate/fft.h), so the CPU's transfer functions apply unchanged.
#pragma once

#include <vulkan/vulkan.h>

#include <memory>
#include <string>

namespace holo {

class VulkanContext;

class VulkanFft {
  public:
    // Plans (VkFFT generates and compiles its shaders here: slow on lavapipe, once; or loads
    // them from the disk cache in `cacheFolder`, VulkanCacheFolder of the run's
    // propagate.cache_dir, "" for none).
    VulkanFft(VulkanContext& context, const std::string& cacheFolder, int nx, int ny, int batches,
              VkBuffer* buffer, VkDeviceSize bytes);
    ~VulkanFft();
    VulkanFft(const VulkanFft&) = delete;
    VulkanFft& operator=(const VulkanFft&) = delete;

    // Whether the plan was made from the kernels an earlier process compiled (docs/gpu.md
    // "Caches on disk") rather than compiled here.
    bool LoadedFromDisk() const;

    // Appends the forward (inverse = false) or inverse transform to `commands`, on the planned
    // buffer or on `buffer`, another of the same size.
    void Record(VkCommandBuffer commands, bool inverse, VkBuffer* buffer = nullptr);

  private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace holo
