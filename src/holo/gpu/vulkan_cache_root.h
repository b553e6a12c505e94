// Where the Vulkan backend keeps its files between processes (docs/gpu.md "Caches on disk"),
// declared apart from the backend so that the stages which first see a run's options call it in
// every build (a no-op without HOLO_VULKAN).
#pragma once

#include <string>

namespace holo {

// Gives the Vulkan caches a run's propagate.cache_dir (`cacheDir`, "" for the default root):
// they go to <VulkanCacheFolder(cacheDir)>, the transfer cache's root's vulkan/ folder. Called
// with the options before the backend or the rays use the device: by MakeVulkanFrameBackend and
// by the point pipeline before MakeDeviceRays. The pipeline cache is one per process (the
// shared context's): the first call's folder keeps it for the process's life, and later calls
// with another value leave it there; VkFFT's files follow each frame backend's own options.
// A context made before the first call (VulkanProblem()) reads no pipeline file until then,
// and loads that folder's file into its cache when the call comes.
void SetVulkanCacheRoot(const std::string& cacheDir);

}  // namespace holo
