// A run's settings for the Vulkan side, given before the backend or the rays use the device:
// where it keeps its files between processes (docs/gpu.md "Caches on disk") and which device it
// runs on ("Choosing the device"). Declared apart from the backend so that the stages which
// first see a run's options call them in every build (no-ops without HOLO_VULKAN).
#pragma once

#include <string>
#include <vector>

#include "holo/gpu/device_choice.h"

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

// Gives the Vulkan side a run's render.device (ChooseGpuDevice, with LauncherLocalRank). The
// device is one per process (the shared context's): before it is made, the value decides it,
// and a value other than "auto" makes it at once, so that a value naming no device throws
// InputError here (naming render.device) rather than later; once it is made, a value that names
// another device throws InputError too. Where no Vulkan device can be made at all, nothing is
// thrown here: the backend and the rays say so when they ask for it.
void SetVulkanDevice(const std::string& choice);

// The devices the Vulkan loader lists, as the choice sees them, and the one `choice` names
// (nullopt where none is usable); `why` says why the list is empty (no loader, no driver, a
// build without HOLO_VULKAN). For `holo info --devices`; throws as ChooseGpuDevice does.
std::vector<GpuDeviceInfo> ListVulkanDevices(const std::string& choice, std::optional<std::size_t>& chosen,
                                             std::string& why);

}  // namespace holo
