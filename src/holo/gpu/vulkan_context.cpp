#include "holo/gpu/vulkan_context.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "holo/gpu/device_choice.h"
#include "holo/gpu/gpu_disk.h"
#include "holo/gpu/vulkan_run.h"
#include "holo/gpu/vulkan_disk_cache.h"
#include "holo/gpu/shaders/accumulate.spv.h"
#include "holo/gpu/shaders/embed.spv.h"
#include "holo/gpu/shaders/encode.spv.h"
#include "holo/gpu/shaders/intersect_rchit.spv.h"
#include "holo/gpu/shaders/intersect_rgen.spv.h"
#include "holo/gpu/shaders/intersect_rmiss.spv.h"
#include "holo/gpu/shaders/multiply.spv.h"
#include "holo/gpu/shaders/occlude.spv.h"
#include "holo/gpu/shaders/occlusion_rgen.spv.h"
#include "holo/gpu/shaders/occlusion_rmiss.spv.h"
#include "holo/gpu/shaders/prepare.spv.h"
#include "holo/gpu/shaders/primary_rgen.spv.h"
#include "holo/gpu/shaders/project.spv.h"
#include "holo/gpu/shaders/surface.spv.h"
#include "holo/gpu/shaders/viewdraw.spv.h"
#include "holo/gpu/shaders/scan.spv.h"
#include "holo/gpu/shaders/shade_rgen.spv.h"
#include "holo/gpu/shaders/sort.spv.h"
#include "holo/gpu/shaders/splat.spv.h"
#include "holo/gpu/shaders/sum.spv.h"
#include "holo/util/error.h"

namespace holo {

bool VulkanSwitchOn(const char* name) {
    const char* value = std::getenv(name);
    return value && *value && std::string(value) != "0";
}

bool VulkanHostPointsForced() { return VulkanSwitchOn("HOLO_VULKAN_HOST_POINTS"); }

bool VulkanHostSurfacesForced() { return VulkanSwitchOn("HOLO_VULKAN_HOST_SURFACES"); }

void RecordBarrier(VkCommandBuffer commands, VkPipelineStageFlags from, VkPipelineStageFlags to) {
    // Only the accesses the stages have (the shader stages' and the transfer's).
    const VkPipelineStageFlags shaders = VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR;
    const auto has = [](VkPipelineStageFlags stages, VkPipelineStageFlags stage) { return (stages & stage) != 0; };
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = (has(from, shaders) ? VK_ACCESS_SHADER_WRITE_BIT : 0) |
                            (has(from, VK_PIPELINE_STAGE_TRANSFER_BIT) ? VK_ACCESS_TRANSFER_WRITE_BIT : 0);
    barrier.dstAccessMask = (has(to, shaders) ? VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT : 0) |
                            (has(to, VK_PIPELINE_STAGE_TRANSFER_BIT) ? VK_ACCESS_TRANSFER_READ_BIT : 0);
    vkCmdPipelineBarrier(commands, from, to, 0, 1, &barrier, 0, nullptr, 0, nullptr);
}

void RecordDispatch(VkCommandBuffer commands, const ComputeKernel& kernel, VkDescriptorSet set, const void* push,
                    uint32_t pushBytes, uint32_t x, uint32_t y) {
    vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_COMPUTE, kernel.pipeline);
    vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_COMPUTE, kernel.layout, 0, 1, &set, 0, nullptr);
    if (pushBytes) vkCmdPushConstants(commands, kernel.layout, VK_SHADER_STAGE_COMPUTE_BIT, 0, pushBytes, push);
    vkCmdDispatch(commands, x, y, 1);
}

void CheckVulkan(VkResult result, const char* what) {
    if (result != VK_SUCCESS) throw std::runtime_error(fmt::format("Vulkan: {} failed (VkResult {})", what, int(result)));
}

// Why no device could be made, so that later calls fail the same way without retrying.
struct VulkanSharedState {
    std::mutex mutex;
    std::unique_ptr<VulkanContext> context;
    std::string failure;
    // The propagate.cache_dir of the first run that reached the Vulkan side (SetVulkanCacheRoot).
    std::optional<std::string> cacheRoot;
    std::string deviceChoice = "auto";  // render.device (SetVulkanDevice)
};

namespace {

VulkanSharedState& State() {
    static VulkanSharedState state;
    return state;
}

[[noreturn]] void NoDevice(const std::string& why) {
    throw InputError(fmt::format("render.backend = \"vulkan\": {}", why));
}

// A render.device that names no usable device: the user's value, not a missing driver, so it
// is not kept as the reason that no device can be made.
class DeviceChoiceError : public InputError {
  public:
    using InputError::InputError;
};

int DeviceRank(VkPhysicalDeviceType type) {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;  // lavapipe: correct, slow
        default: return 4;
    }
}

// A Vulkan 1.3 instance; validation comes from VK_INSTANCE_LAYERS when asked for.
VkResult MakeInstance(VkInstance* instance) {
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "holo";
    app.apiVersion = VK_API_VERSION_1_3;
    VkInstanceCreateInfo instanceInfo{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    instanceInfo.pApplicationInfo = &app;
    return vkCreateInstance(&instanceInfo, nullptr, instance);
}

std::string NoInstance(VkResult result) {
    return fmt::format("no Vulkan 1.3 instance (VkResult {}): is a Vulkan driver installed? (docs/gpu.md)", int(result));
}

const char* const kNoDevices = "no Vulkan device found (docs/gpu.md: mesa-vulkan-drivers gives lavapipe)";

// Whether the physical device offers each of `names`: the ones it lacks, space-separated.
std::string MissingExtensions(VkPhysicalDevice physical, std::initializer_list<const char*> names) {
    uint32_t count = 0;
    vkEnumerateDeviceExtensionProperties(physical, nullptr, &count, nullptr);
    std::vector<VkExtensionProperties> extensions(count);
    vkEnumerateDeviceExtensionProperties(physical, nullptr, &count, extensions.data());
    std::string missing;
    for (const char* name : names) {
        bool found = false;
        for (const VkExtensionProperties& e : extensions) found = found || std::string(e.extensionName) == name;
        if (!found) missing += fmt::format(" {}", name);
    }
    return missing;
}

// Why the mesh splat cannot run on `physical` ("" when it can).
std::string MeshShaderSupport(VkPhysicalDevice physical, const std::string& name) {
    if (!MissingExtensions(physical, {VK_EXT_MESH_SHADER_EXTENSION_NAME}).empty()) return fmt::format("the Vulkan device {} has no {}", name, VK_EXT_MESH_SHADER_EXTENSION_NAME);
    VkPhysicalDeviceMeshShaderFeaturesEXT mesh{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MESH_SHADER_FEATURES_EXT};
    VkPhysicalDeviceVulkan13Features features13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    features13.pNext = &mesh;
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    features.pNext = &features13;
    vkGetPhysicalDeviceFeatures2(physical, &features);
    VkPhysicalDeviceMeshShaderPropertiesEXT limits{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MESH_SHADER_PROPERTIES_EXT};
    VkPhysicalDeviceProperties2 properties{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    properties.pNext = &limits;
    vkGetPhysicalDeviceProperties2(physical, &properties);
    VkFormatProperties format;
    vkGetPhysicalDeviceFormatProperties(physical, VK_FORMAT_R32G32_SFLOAT, &format);
    const VkFormatFeatureFlags blend = VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BIT | VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT;
    std::string missing;
    auto need = [&](bool ok, const char* what) {
        if (!ok) missing += fmt::format("{}{}", missing.empty() ? "" : ", ", what);
    };
    need(mesh.meshShader && mesh.taskShader, "the meshShader and taskShader features");
    need(features13.dynamicRendering, "dynamicRendering");
    need(features.features.fragmentStoresAndAtomics, "fragmentStoresAndAtomics");
    need((format.optimalTilingFeatures & blend) == blend, "blending into R32G32_SFLOAT");
    // diskfan.mesh: 80 invocations, 240 vertices, 80 triangles per workgroup.
    need(limits.maxMeshWorkGroupInvocations >= 80 && limits.maxMeshOutputVertices >= 240 &&
             limits.maxMeshOutputPrimitives >= 80,
         "80 mesh invocations, 240 vertices and 80 primitives per workgroup");
    if (!missing.empty()) return fmt::format("the Vulkan device {} lacks {}", name, missing);
    return "";
}

// Why the GPU's rays cannot run on `physical` ("" when they can).
std::string RayTracingMissing(VkPhysicalDevice physical, const std::string& name) {
    if (VulkanSwitchOn("HOLO_VULKAN_NO_RAY_TRACING"))
        return "ray tracing switched off by HOLO_VULKAN_NO_RAY_TRACING";
    std::string missing = MissingExtensions(physical, {VK_KHR_ACCELERATION_STRUCTURE_EXTENSION_NAME,
                                                        VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME,
                                                        VK_KHR_DEFERRED_HOST_OPERATIONS_EXTENSION_NAME});
    if (!missing.empty()) return fmt::format("{} lacks{}", name, missing);
    VkPhysicalDeviceVulkan12Features vulkan12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
    VkPhysicalDeviceAccelerationStructureFeaturesKHR accel{
        VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ACCELERATION_STRUCTURE_FEATURES_KHR};
    VkPhysicalDeviceRayTracingPipelineFeaturesKHR ray{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_FEATURES_KHR};
    vulkan12.pNext = &accel;
    accel.pNext = &ray;
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    features.pNext = &vulkan12;
    vkGetPhysicalDeviceFeatures2(physical, &features);
    if (!accel.accelerationStructure) missing += " accelerationStructure";
    if (!ray.rayTracingPipeline) missing += " rayTracingPipeline";
    if (!vulkan12.bufferDeviceAddress) missing += " bufferDeviceAddress";
    if (!features.features.shaderInt64) missing += " shaderInt64";
    return missing.empty() ? std::string() : fmt::format("{} lacks the features{}", name, missing);
}

// Why ray queries cannot run on `physical` ("" when they can).
std::string RayQueryMissing(VkPhysicalDevice physical, const std::string& name) {
    if (VulkanSwitchOn("HOLO_VULKAN_NO_RAY_QUERY"))
        return "ray queries switched off by HOLO_VULKAN_NO_RAY_QUERY";
    if (!MissingExtensions(physical, {VK_KHR_RAY_QUERY_EXTENSION_NAME}).empty())
        return fmt::format("{} lacks {}", name, VK_KHR_RAY_QUERY_EXTENSION_NAME);
    VkPhysicalDeviceRayQueryFeaturesKHR query{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_QUERY_FEATURES_KHR};
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    features.pNext = &query;
    vkGetPhysicalDeviceFeatures2(physical, &features);
    return query.rayQuery ? std::string() : fmt::format("{} lacks the rayQuery feature", name);
}

// What of the backend runs on a usable device, as the context will find it (the same checks,
// HOLO_VULKAN_NO_RAY_TRACING and HOLO_VULKAN_NO_RAY_QUERY included) and its memory.
std::string Capabilities(VkPhysicalDevice physical, const std::string& name, const VkPhysicalDeviceFeatures& features) {
    VkPhysicalDeviceMemoryProperties memory;
    vkGetPhysicalDeviceMemoryProperties(physical, &memory);
    VkDeviceSize local = 0;
    for (uint32_t h = 0; h < memory.memoryHeapCount; ++h)
        if (memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT)
            local = std::max(local, memory.memoryHeaps[h].size);
    const bool rays = RayTracingMissing(physical, name).empty();
    const bool queries = rays && RayQueryMissing(physical, name).empty();  // the context asks both
    const auto yes = [](bool ok) { return ok ? "yes" : "no"; };
    return fmt::format("GPU rays (ray-tracing pipeline) {}, ray queries {}, mesh splat {}, shaderInt64 {}; "
                       "{:.1f} GiB device-local",
                       yes(rays), yes(queries), yes(MeshShaderSupport(physical, name).empty()),
                       yes(features.shaderInt64), double(local) / double(1ull << 30));
}

// One device the loader lists: what the choice sees, and what the context takes from it.
struct DeviceCandidate {
    GpuDeviceInfo info;
    VkPhysicalDevice physical = VK_NULL_HANDLE;
    VkPhysicalDeviceProperties properties{};
    uint32_t queueFamily = 0, timestampValidBits = 0;
};

// Every device in the loader's order, with why holo cannot use it: Vulkan 1.3, shaderFloat64
// and a compute queue (its first) are needed; `capabilities`: each usable one's (holo info).
std::vector<DeviceCandidate> ListDevices(VkInstance instance, bool capabilities) {
    uint32_t count = 0;
    vkEnumeratePhysicalDevices(instance, &count, nullptr);
    std::vector<VkPhysicalDevice> devices(count);
    vkEnumeratePhysicalDevices(instance, &count, devices.data());
    std::vector<DeviceCandidate> out;
    for (VkPhysicalDevice physical : devices) {
        DeviceCandidate c;
        c.physical = physical;
        vkGetPhysicalDeviceProperties(physical, &c.properties);
        c.info.name = c.properties.deviceName;
        c.info.rank = DeviceRank(c.properties.deviceType);
        VkPhysicalDeviceFeatures features;
        vkGetPhysicalDeviceFeatures(physical, &features);
        uint32_t families = 0;
        vkGetPhysicalDeviceQueueFamilyProperties(physical, &families, nullptr);
        std::vector<VkQueueFamilyProperties> familyProperties(families);
        vkGetPhysicalDeviceQueueFamilyProperties(physical, &families, familyProperties.data());
        bool compute = false;
        for (uint32_t f = 0; f < families && !compute; ++f)
            if (familyProperties[f].queueFlags & VK_QUEUE_COMPUTE_BIT) {
                compute = true;
                c.queueFamily = f;
                c.timestampValidBits = familyProperties[f].timestampValidBits;
            }
        if (c.properties.apiVersion < VK_API_VERSION_1_3 || !features.shaderFloat64)
            c.info.unusable = "needs Vulkan 1.3 and shaderFloat64";
        else if (!compute)
            c.info.unusable = "no compute queue";
        else if (capabilities)
            c.info.capabilities = Capabilities(physical, c.info.name, features);
        out.push_back(std::move(c));
    }
    return out;
}

// The launcher's rank where the choice is "auto" (the only one that reads it), else 0.
int ChoiceRank(const std::string& choice) { return choice == "auto" ? LauncherLocalRank() : 0; }

}  // namespace

// The shared context, made with the state's settings where it is not yet (the state locked).
VulkanContext& VulkanContext::SharedLocked(VulkanSharedState& state) {
    if (state.context) return *state.context;
    if (!state.failure.empty()) NoDevice(state.failure);
    try {
        std::optional<std::string> cacheFolder;
        if (state.cacheRoot) cacheFolder = VulkanCacheFolder(*state.cacheRoot);
        state.context.reset(new VulkanContext(cacheFolder, state.deviceChoice, ChoiceRank(state.deviceChoice)));
    } catch (const DeviceChoiceError&) {
        throw;
    } catch (const InputError& e) {
        state.failure = e.what();
        const std::string prefix = "render.backend = \"vulkan\": ";
        if (state.failure.rfind(prefix, 0) == 0) state.failure = state.failure.substr(prefix.size());
        throw;
    } catch (const std::exception& e) {
        state.failure = e.what();
        NoDevice(state.failure);
    }
    return *state.context;
}

VulkanContext& VulkanContext::Shared() {
    VulkanSharedState& state = State();
    std::lock_guard<std::mutex> guard(state.mutex);
    return SharedLocked(state);
}

void SetVulkanCacheRoot(const std::string& cacheDir) {
    VulkanSharedState& state = State();
    std::lock_guard<std::mutex> guard(state.mutex);
    if (state.cacheRoot) return;  // the pipeline cache stays in the first run's folder
    state.cacheRoot = cacheDir;
    if (state.context) state.context->LoadPipelineCache(VulkanCacheFolder(cacheDir));
}

void SetVulkanDevice(const std::string& choice) {
    VulkanSharedState& state = State();
    std::lock_guard<std::mutex> guard(state.mutex);
    if (state.context) {
        const VulkanContext& context = *state.context;
        if (choice == "auto") return;  // whichever device the process has
        const std::size_t wanted = *ChooseGpuDevice(context.Devices(), choice, 0);  // not "auto": no rank
        if (wanted != context.DeviceIndex())
            ThrowInput("render.device = \"{}\": names [{}] {}, but this process already runs on [{}] {} (its first "
                       "run's choice; one device per process)",
                       choice, wanted, context.Devices()[wanted].name, context.DeviceIndex(), context.DeviceName());
        return;
    }
    state.deviceChoice = choice;
    if (choice == "auto" || !state.failure.empty()) return;
    try {
        VulkanContext::SharedLocked(state);
    } catch (const DeviceChoiceError&) {
        throw;
    } catch (const InputError&) {
        // No device at all: kept in the state; the backend and the rays say so when they ask.
    }
}

std::vector<GpuDeviceInfo> ListVulkanDevices(const std::string& choice, std::optional<std::size_t>& chosen,
                                             std::string& why) {
    // An instance of its own: the loader lists the devices in the same order as for the context.
    VkInstance instance = VK_NULL_HANDLE;
    const VkResult result = MakeInstance(&instance);
    if (result != VK_SUCCESS) {
        why = NoInstance(result);
        chosen = std::nullopt;
        return {};
    }
    std::vector<GpuDeviceInfo> devices;
    for (DeviceCandidate& c : ListDevices(instance, true)) devices.push_back(std::move(c.info));
    vkDestroyInstance(instance, nullptr);
    if (devices.empty()) why = kNoDevices;
    chosen = ChooseGpuDevice(devices, choice, ChoiceRank(choice));
    return devices;
}

VulkanContext::VulkanContext(const std::optional<std::string>& cacheFolder, const std::string& deviceChoice,
                             int localRank) {
    // ---- Instance: Vulkan 1.3.
    VkResult result = MakeInstance(&instance_);
    if (result != VK_SUCCESS) NoDevice(NoInstance(result));

    // ---- Physical device: render.device (SetVulkanDevice), by default a discrete GPU first,
    // lavapipe last; it needs Vulkan 1.3, float64 and a compute queue.
    try {
        const std::vector<DeviceCandidate> candidates = ListDevices(instance_, false);
        for (const DeviceCandidate& c : candidates) devices_.push_back(c.info);
        std::optional<std::size_t> chosen;
        try {
            chosen = ChooseGpuDevice(devices_, deviceChoice, localRank);
        } catch (const InputError& e) {
            throw DeviceChoiceError(e.what());
        }
        if (!chosen) {
            std::string rejected;
            for (const GpuDeviceInfo& d : devices_) rejected += fmt::format(" {} ({});", d.name, d.unusable);
            NoDevice(devices_.empty() ? std::string(kNoDevices) : fmt::format("no usable Vulkan device:{}", rejected));
        }
        deviceIndex_ = *chosen;
        const DeviceCandidate& c = candidates[*chosen];
        const VkPhysicalDeviceProperties& properties = c.properties;
        physical_ = c.physical;
        queueFamily_ = c.queueFamily;
        deviceName_ = properties.deviceName;
        cpuDevice_ = properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
        deviceTag_ = DeviceCacheTag(properties);
        std::memcpy(pipelineCacheUuid_, properties.pipelineCacheUUID, VK_UUID_SIZE);
        vendorId_ = properties.vendorID;
        deviceId_ = properties.deviceID;
        timestampPeriod_ = properties.limits.timestampPeriod;
        maxStorageBufferRange_ = properties.limits.maxStorageBufferRange;
        timestampBits_ = properties.limits.timestampComputeAndGraphics ? c.timestampValidBits : 0;
        vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);
        maxStorageBufferRange_ = std::min<VkDeviceSize>(maxStorageBufferRange_, VulkanMaxBufferBytes());

        // ---- Device: one compute queue; float64 for the per-row constants of the splat.
        const float priority = 1.0f;
        VkDeviceQueueCreateInfo queueInfo{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
        queueInfo.queueFamilyIndex = queueFamily_;
        queueInfo.queueCount = 1;
        queueInfo.pQueuePriorities = &priority;
        VkPhysicalDeviceFeatures features{};
        features.shaderFloat64 = VK_TRUE;
        {  // 64-bit integers where the device has them: the splat's preparation (prepare.comp)
            VkPhysicalDeviceFeatures offered;
            vkGetPhysicalDeviceFeatures(physical_, &offered);
            hasInt64_ = offered.shaderInt64 == VK_TRUE;
            features.shaderInt64 = offered.shaderInt64;
        }
        VkDeviceCreateInfo deviceInfo{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
        deviceInfo.queueCreateInfoCount = 1;
        deviceInfo.pQueueCreateInfos = &queueInfo;
        deviceInfo.pEnabledFeatures = &features;
        // Optional features, each only where the device has all it needs: the mesh splat
        // (render.splat = "mesh") and ray tracing (docs/gpu.md "Rays"); the rest of the backend
        // runs without either. Their feature structs are chained in front of deviceInfo.pNext.
        std::vector<const char*> extensions;
        VkPhysicalDeviceMeshShaderFeaturesEXT meshFeatures{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MESH_SHADER_FEATURES_EXT};
        VkPhysicalDeviceVulkan13Features features13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
        meshProblem_ = MeshShaderSupport(physical_, deviceName_);
        if (meshProblem_.empty()) {
            meshFeatures.meshShader = meshFeatures.taskShader = VK_TRUE;
            features13.dynamicRendering = VK_TRUE;
            features13.pNext = &meshFeatures;
            meshFeatures.pNext = const_cast<void*>(deviceInfo.pNext);
            deviceInfo.pNext = &features13;
            features.fragmentStoresAndAtomics = VK_TRUE;
            extensions.push_back(VK_EXT_MESH_SHADER_EXTENSION_NAME);
        }
        VkPhysicalDeviceVulkan12Features vulkan12{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_2_FEATURES};
        VkPhysicalDeviceAccelerationStructureFeaturesKHR accelFeatures{
            VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ACCELERATION_STRUCTURE_FEATURES_KHR};
        VkPhysicalDeviceRayTracingPipelineFeaturesKHR rayFeatures{
            VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_FEATURES_KHR};
        VkPhysicalDeviceRayQueryFeaturesKHR queryFeatures{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_QUERY_FEATURES_KHR};
        rayTracingProblem_ = RayTracingMissing(physical_, deviceName_);
        if (rayTracingProblem_.empty()) {
            vulkan12.bufferDeviceAddress = VK_TRUE;
            accelFeatures.accelerationStructure = VK_TRUE;
            rayFeatures.rayTracingPipeline = VK_TRUE;
            vulkan12.pNext = &accelFeatures;
            accelFeatures.pNext = &rayFeatures;
            rayFeatures.pNext = const_cast<void*>(deviceInfo.pNext);
            deviceInfo.pNext = &vulkan12;
            for (const char* name : {VK_KHR_ACCELERATION_STRUCTURE_EXTENSION_NAME, VK_KHR_RAY_TRACING_PIPELINE_EXTENSION_NAME,
                                     VK_KHR_DEFERRED_HOST_OPERATIONS_EXTENSION_NAME})
                extensions.push_back(name);
            features.shaderInt64 = VK_TRUE;
            rayQueryProblem_ = RayQueryMissing(physical_, deviceName_);
            if (rayQueryProblem_.empty()) {
                queryFeatures.rayQuery = VK_TRUE;
                queryFeatures.pNext = const_cast<void*>(deviceInfo.pNext);
                deviceInfo.pNext = &queryFeatures;
                extensions.push_back(VK_KHR_RAY_QUERY_EXTENSION_NAME);
            }
        } else {
            rayQueryProblem_ = rayTracingProblem_;
        }
        deviceInfo.enabledExtensionCount = uint32_t(extensions.size());
        deviceInfo.ppEnabledExtensionNames = extensions.data();
        CheckVulkan(vkCreateDevice(physical_, &deviceInfo, nullptr, &device_), "vkCreateDevice");
        if (HasRayTracing()) {
            auto load = [&](auto& function, const char* name) {
                function = reinterpret_cast<std::remove_reference_t<decltype(function)>>(vkGetDeviceProcAddr(device_, name));
                if (!function) throw std::runtime_error(fmt::format("Vulkan: {} missing", name));
            };
            load(rt_.createAccelerationStructure, "vkCreateAccelerationStructureKHR");
            load(rt_.destroyAccelerationStructure, "vkDestroyAccelerationStructureKHR");
            load(rt_.getBuildSizes, "vkGetAccelerationStructureBuildSizesKHR");
            load(rt_.getAccelerationStructureAddress, "vkGetAccelerationStructureDeviceAddressKHR");
            load(rt_.cmdBuild, "vkCmdBuildAccelerationStructuresKHR");
            load(rt_.createRayTracingPipelines, "vkCreateRayTracingPipelinesKHR");
            load(rt_.getShaderGroupHandles, "vkGetRayTracingShaderGroupHandlesKHR");
            load(rt_.cmdTraceRays, "vkCmdTraceRaysKHR");
            VkPhysicalDeviceAccelerationStructurePropertiesKHR accelProperties{
                VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_ACCELERATION_STRUCTURE_PROPERTIES_KHR};
            rayProperties_ = {VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_RAY_TRACING_PIPELINE_PROPERTIES_KHR};
            rayProperties_.pNext = &accelProperties;
            VkPhysicalDeviceProperties2 properties{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
            properties.pNext = &rayProperties_;
            vkGetPhysicalDeviceProperties2(physical_, &properties);
            rayProperties_.pNext = nullptr;
            scratchAlignment_ = std::max<VkDeviceSize>(accelProperties.minAccelerationStructureScratchOffsetAlignment, 1);
        }
        vkGetDeviceQueue(device_, queueFamily_, 0, &queue_);
        if (meshProblem_.empty()) {
            drawMeshTasks_ = reinterpret_cast<PFN_vkCmdDrawMeshTasksEXT>(
                vkGetDeviceProcAddr(device_, "vkCmdDrawMeshTasksEXT"));
            drawMeshTasksIndirect_ = reinterpret_cast<PFN_vkCmdDrawMeshTasksIndirectEXT>(
                vkGetDeviceProcAddr(device_, "vkCmdDrawMeshTasksIndirectEXT"));
            if (!drawMeshTasks_ || !drawMeshTasksIndirect_)
                meshProblem_ = fmt::format("the Vulkan driver of {} has no vkCmdDrawMeshTasksEXT or "
                                           "vkCmdDrawMeshTasksIndirectEXT", deviceName_);
        }
        VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
        poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        poolInfo.queueFamilyIndex = queueFamily_;
        CheckVulkan(vkCreateCommandPool(device_, &poolInfo, nullptr, &commandPool_), "vkCreateCommandPool");
        CreatePipelineCache(cacheFolder);

        // ---- The compute kernels; push-constant sizes match the shaders' blocks.
        splat_ = MakeKernel(kSplatSpirv, sizeof(kSplatSpirv), 5, 48);
        multiply_ = MakeKernel(kMultiplySpirv, sizeof(kMultiplySpirv), 2, 4);
        encode_ = MakeKernel(kEncodeSpirv, sizeof(kEncodeSpirv), 4, 36);
        spectrumSum_ = MakeKernel(kSumSpirv, sizeof(kSumSpirv), 3, 20);
        embed_ = MakeKernel(kEmbedSpirv, sizeof(kEmbedSpirv), 2, 32);
        accumulate_ = MakeKernel(kAccumulateSpirv, sizeof(kAccumulateSpirv), 2, 8);
        if (hasInt64_) prepare_ = MakeKernel(kPrepareSpirv, sizeof(kPrepareSpirv), 13, 4);
        if (hasInt64_) {
            scan_ = MakeKernel(kScanSpirv, sizeof(kScanSpirv), 4, sizeof(ScanPush));
            sort_ = MakeKernel(kSortSpirv, sizeof(kSortSpirv), 2, 4);
        }
    } catch (...) {
        Release();  // a constructor that throws runs no destructor
        throw;
    }
}

VulkanContext::~VulkanContext() { Release(); }

const ComputeKernel& VulkanContext::OccludeKernel() {
    HOLO_CHECK(HasRayQuery());
    std::lock_guard<std::mutex> guard(rayKernelMutex_);
    if (!occlude_.pipeline) occlude_ = MakeKernel(kOccludeSpirv, sizeof(kOccludeSpirv), 5, 0, true);
    return occlude_;
}

const ComputeKernel& VulkanContext::ProjectKernel() {
    std::lock_guard<std::mutex> guard(rayKernelMutex_);
    if (!project_.pipeline) project_ = MakeKernel(kProjectSpirv, sizeof(kProjectSpirv), 6, 0);
    return project_;
}

const ComputeKernel& VulkanContext::ViewDrawKernel() {
    std::lock_guard<std::mutex> guard(rayKernelMutex_);
    if (!viewDraw_.pipeline) viewDraw_ = MakeKernel(kViewdrawSpirv, sizeof(kViewdrawSpirv), 8, sizeof(uint32_t));
    return viewDraw_;
}

const ComputeKernel& VulkanContext::SurfaceKernel() {
    std::lock_guard<std::mutex> guard(rayKernelMutex_);
    if (!surface_.pipeline) surface_ = MakeKernel(kSurfaceSpirv, sizeof(kSurfaceSpirv), 11, sizeof(uint32_t));
    return surface_;
}

const RayKernel& VulkanContext::OcclusionKernel() {
    HOLO_CHECK(HasRayTracing());
    std::lock_guard<std::mutex> guard(rayKernelMutex_);
    if (!occlusion_.pipeline)
        occlusion_ = MakeRayKernel(kOcclusionRgenSpirv, sizeof(kOcclusionRgenSpirv), kOcclusionRmissSpirv,
                                   sizeof(kOcclusionRmissSpirv), 5);
    return occlusion_;
}

const RayKernel& VulkanContext::ShadeKernel() {
    HOLO_CHECK(HasRayTracing());
    std::lock_guard<std::mutex> guard(rayKernelMutex_);
    if (!shade_.pipeline)
        shade_ = MakeRayKernel(kShadeRgenSpirv, sizeof(kShadeRgenSpirv), kOcclusionRmissSpirv,
                               sizeof(kOcclusionRmissSpirv), 6);
    return shade_;
}

const RayKernel& VulkanContext::IntersectKernel() {
    HOLO_CHECK(HasRayTracing());
    std::lock_guard<std::mutex> guard(rayKernelMutex_);
    if (!intersect_.pipeline)
        intersect_ = MakeRayKernel(kIntersectRgenSpirv, sizeof(kIntersectRgenSpirv), kIntersectRmissSpirv,
                                   sizeof(kIntersectRmissSpirv), 4, kIntersectRchitSpirv, sizeof(kIntersectRchitSpirv));
    return intersect_;
}

const RayKernel& VulkanContext::PrimaryKernel() {
    HOLO_CHECK(HasRayTracing());
    std::lock_guard<std::mutex> guard(rayKernelMutex_);
    if (!primary_.pipeline)
        primary_ = MakeRayKernel(kPrimaryRgenSpirv, sizeof(kPrimaryRgenSpirv), kIntersectRmissSpirv,
                                 sizeof(kIntersectRmissSpirv), 4, kIntersectRchitSpirv,
                                 sizeof(kIntersectRchitSpirv));
    return primary_;
}

RayKernel VulkanContext::MakeRayKernel(const uint32_t* raygen, std::size_t raygenBytes, const uint32_t* miss,
                                       std::size_t missBytes, int bindings, const uint32_t* closestHit,
                                       std::size_t closestHitBytes) {
    RayKernel kernel;
    kernel.bindings = bindings;
    std::vector<VkDescriptorSetLayoutBinding> layoutBindings(bindings);
    for (int b = 0; b < bindings; ++b) {
        layoutBindings[b] = {};
        layoutBindings[b].binding = uint32_t(b);
        layoutBindings[b].descriptorType =
            b == 0 ? VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        layoutBindings[b].descriptorCount = 1;
        layoutBindings[b].stageFlags = VK_SHADER_STAGE_RAYGEN_BIT_KHR;
    }
    try {
        VkDescriptorSetLayoutCreateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
        setInfo.bindingCount = uint32_t(bindings);
        setInfo.pBindings = layoutBindings.data();
        CheckVulkan(vkCreateDescriptorSetLayout(device_, &setInfo, nullptr, &kernel.setLayout),
                    "vkCreateDescriptorSetLayout");
        VkPipelineLayoutCreateInfo layoutInfo{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        layoutInfo.setLayoutCount = 1;
        layoutInfo.pSetLayouts = &kernel.setLayout;
        CheckVulkan(vkCreatePipelineLayout(device_, &layoutInfo, nullptr, &kernel.layout), "vkCreatePipelineLayout");
        VkShaderModule modules[3] = {VK_NULL_HANDLE, VK_NULL_HANDLE, VK_NULL_HANDLE};
        const uint32_t* codes[3] = {raygen, miss, closestHit};
        const std::size_t sizes[3] = {raygenBytes, missBytes, closestHitBytes};
        VkPipelineShaderStageCreateInfo stages[3];
        const VkShaderStageFlagBits stageBits[3] = {VK_SHADER_STAGE_RAYGEN_BIT_KHR, VK_SHADER_STAGE_MISS_BIT_KHR,
                                                    VK_SHADER_STAGE_CLOSEST_HIT_BIT_KHR};
        const int stageCount = closestHit ? 3 : 2;
        VkResult result = VK_SUCCESS;
        for (int k = 0; k < stageCount && result == VK_SUCCESS; ++k) {
            VkShaderModuleCreateInfo moduleInfo{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
            moduleInfo.codeSize = sizes[k];
            moduleInfo.pCode = codes[k];
            result = vkCreateShaderModule(device_, &moduleInfo, nullptr, &modules[k]);
            stages[k] = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
            stages[k].stage = stageBits[k];
            stages[k].module = modules[k];
            stages[k].pName = "main";
        }
        // Groups: ray generation, miss, and one triangle hit group (its closest-hit shader or none).
        VkRayTracingShaderGroupCreateInfoKHR groups[3];
        for (int g = 0; g < 3; ++g) {
            groups[g] = {VK_STRUCTURE_TYPE_RAY_TRACING_SHADER_GROUP_CREATE_INFO_KHR};
            groups[g].type = g < 2 ? VK_RAY_TRACING_SHADER_GROUP_TYPE_GENERAL_KHR
                                   : VK_RAY_TRACING_SHADER_GROUP_TYPE_TRIANGLES_HIT_GROUP_KHR;
            groups[g].generalShader = g < 2 ? uint32_t(g) : VK_SHADER_UNUSED_KHR;
            groups[g].closestHitShader = g == 2 && closestHit ? 2u : VK_SHADER_UNUSED_KHR;
            groups[g].anyHitShader = VK_SHADER_UNUSED_KHR;
            groups[g].intersectionShader = VK_SHADER_UNUSED_KHR;
        }
        if (result == VK_SUCCESS) {
            VkRayTracingPipelineCreateInfoKHR pipelineInfo{VK_STRUCTURE_TYPE_RAY_TRACING_PIPELINE_CREATE_INFO_KHR};
            pipelineInfo.stageCount = uint32_t(stageCount);
            pipelineInfo.pStages = stages;
            pipelineInfo.groupCount = 3;
            pipelineInfo.pGroups = groups;
            pipelineInfo.maxPipelineRayRecursionDepth = 1;
            pipelineInfo.layout = kernel.layout;
            result = rt_.createRayTracingPipelines(device_, VK_NULL_HANDLE, pipelineCache_, 1, &pipelineInfo, nullptr,
                                                   &kernel.pipeline);
        }
        for (VkShaderModule module : modules)
            if (module) vkDestroyShaderModule(device_, module, nullptr);
        CheckVulkan(result, "vkCreateRayTracingPipelinesKHR");

        // The shader binding table: each group's handle at the start of its own region.
        const uint32_t handleSize = rayProperties_.shaderGroupHandleSize;
        const auto align = [](VkDeviceSize value, VkDeviceSize to) { return (value + to - 1) / to * to; };
        const VkDeviceSize stride = align(handleSize, rayProperties_.shaderGroupHandleAlignment);
        const VkDeviceSize region = align(stride, rayProperties_.shaderGroupBaseAlignment);
        std::vector<uint8_t> handles(std::size_t(handleSize) * 3);
        CheckVulkan(rt_.getShaderGroupHandles(device_, kernel.pipeline, 0, 3, handles.size(), handles.data()),
                    "vkGetRayTracingShaderGroupHandlesKHR");
        kernel.table = CreateBuffer(3 * region + rayProperties_.shaderGroupBaseAlignment,
                                    VK_BUFFER_USAGE_SHADER_BINDING_TABLE_BIT_KHR |
                                        VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT,
                                    MemoryUse::Upload);
        const VkDeviceAddress base = align(BufferAddress(kernel.table), rayProperties_.shaderGroupBaseAlignment);
        const VkDeviceSize skip = base - BufferAddress(kernel.table);
        VkStridedDeviceAddressRegionKHR* regions[3] = {&kernel.raygen, &kernel.miss, &kernel.hit};
        for (int g = 0; g < 3; ++g) {
            std::memcpy(static_cast<uint8_t*>(kernel.table.mapped) + skip + g * region,
                        handles.data() + std::size_t(g) * handleSize, handleSize);
            *regions[g] = {base + g * region, stride, stride};
        }
    } catch (...) {
        DestroyRayKernel(kernel);
        throw;
    }
    return kernel;
}

void VulkanContext::DestroyRayKernel(RayKernel& kernel) {
    if (kernel.pipeline) vkDestroyPipeline(device_, kernel.pipeline, nullptr);
    if (kernel.layout) vkDestroyPipelineLayout(device_, kernel.layout, nullptr);
    if (kernel.setLayout) vkDestroyDescriptorSetLayout(device_, kernel.setLayout, nullptr);
    DestroyBuffer(kernel.table);
    kernel = {};
}

VkDeviceAddress VulkanContext::BufferAddress(const VulkanBuffer& buffer) const {
    VkBufferDeviceAddressInfo info{VK_STRUCTURE_TYPE_BUFFER_DEVICE_ADDRESS_INFO};
    info.buffer = buffer.buffer;
    return vkGetBufferDeviceAddress(device_, &info);
}

void VulkanContext::Release() {
    if (device_ != VK_NULL_HANDLE) {
        vkDeviceWaitIdle(device_);
        DestroyKernel(splat_);
        DestroyKernel(multiply_);
        DestroyKernel(encode_);
        DestroyKernel(spectrumSum_);
        DestroyKernel(embed_);
        DestroyKernel(accumulate_);
        DestroyKernel(prepare_);
        DestroyKernel(scan_);
        DestroyKernel(sort_);
        DestroyKernel(occlude_);
        DestroyKernel(project_);
        DestroyKernel(surface_);
        DestroyKernel(viewDraw_);
        DestroyRayKernel(occlusion_);
        DestroyRayKernel(shade_);
        DestroyRayKernel(intersect_);
        DestroyRayKernel(primary_);
        if (pipelineCache_ != VK_NULL_HANDLE) {
            SavePipelineCache();
            vkDestroyPipelineCache(device_, pipelineCache_, nullptr);
            pipelineCache_ = VK_NULL_HANDLE;
        }
        if (commandPool_ != VK_NULL_HANDLE) vkDestroyCommandPool(device_, commandPool_, nullptr);
        vkDestroyDevice(device_, nullptr);
        device_ = VK_NULL_HANDLE;
    }
    if (instance_ != VK_NULL_HANDLE) {
        vkDestroyInstance(instance_, nullptr);
        instance_ = VK_NULL_HANDLE;
    }
}

ComputeKernel VulkanContext::MakeKernel(const uint32_t* code, std::size_t bytes, int bindings, uint32_t pushBytes,
                                        bool sceneBinding) {
    ComputeKernel kernel;
    kernel.bindings = bindings;
    std::vector<VkDescriptorSetLayoutBinding> layoutBindings(bindings);
    for (int b = 0; b < bindings; ++b) {
        layoutBindings[b] = {};
        layoutBindings[b].binding = uint32_t(b);
        layoutBindings[b].descriptorType = b == 0 && sceneBinding ? VK_DESCRIPTOR_TYPE_ACCELERATION_STRUCTURE_KHR
                                                                  : VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        layoutBindings[b].descriptorCount = 1;
        layoutBindings[b].stageFlags = VK_SHADER_STAGE_COMPUTE_BIT;
    }
    VkDescriptorSetLayoutCreateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    setInfo.bindingCount = uint32_t(bindings);
    setInfo.pBindings = layoutBindings.data();
    CheckVulkan(vkCreateDescriptorSetLayout(device_, &setInfo, nullptr, &kernel.setLayout), "vkCreateDescriptorSetLayout");
    VkPushConstantRange push{VK_SHADER_STAGE_COMPUTE_BIT, 0, pushBytes};
    VkPipelineLayoutCreateInfo layoutInfo{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    layoutInfo.setLayoutCount = 1;
    layoutInfo.pSetLayouts = &kernel.setLayout;
    layoutInfo.pushConstantRangeCount = pushBytes > 0 ? 1 : 0;
    layoutInfo.pPushConstantRanges = &push;
    CheckVulkan(vkCreatePipelineLayout(device_, &layoutInfo, nullptr, &kernel.layout), "vkCreatePipelineLayout");
    VkShaderModuleCreateInfo moduleInfo{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    moduleInfo.codeSize = bytes;
    moduleInfo.pCode = code;
    VkShaderModule module;
    CheckVulkan(vkCreateShaderModule(device_, &moduleInfo, nullptr, &module), "vkCreateShaderModule");
    VkComputePipelineCreateInfo pipelineInfo{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    pipelineInfo.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO};
    pipelineInfo.stage.stage = VK_SHADER_STAGE_COMPUTE_BIT;
    pipelineInfo.stage.module = module;
    pipelineInfo.stage.pName = "main";
    pipelineInfo.layout = kernel.layout;
    const VkResult result = vkCreateComputePipelines(device_, pipelineCache_, 1, &pipelineInfo, nullptr, &kernel.pipeline);
    vkDestroyShaderModule(device_, module, nullptr);
    CheckVulkan(result, "vkCreateComputePipelines");
    return kernel;
}

// An empty cache, then the folder's file when the folder is known (else when SetVulkanCacheRoot
// gives it): every pipeline is made with this one handle, so a file read later is merged into it.
void VulkanContext::CreatePipelineCache(const std::optional<std::string>& cacheFolder) {
    cacheBudgetBytes_ = VulkanCacheBudget();  // a bad value is an error even with the caches off
    VkPipelineCacheCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
    CheckVulkan(vkCreatePipelineCache(device_, &info, nullptr, &pipelineCache_), "vkCreatePipelineCache");
    if (cacheFolder) LoadPipelineCache(*cacheFolder);
}

// Points the saves at the folder's file and merges its pipelines into the cache. The file's blob
// is handed to the driver only when holo's own header checks pass and the driver's header
// (VkPipelineCacheHeaderVersionOne) names this device; the driver checks the blob again and may
// refuse it; neither ever fails the run. vkMergePipelineCaches needs the cache to itself: this
// runs while the context is made or before the first run's backend or rays make pipelines.
void VulkanContext::LoadPipelineCache(const std::string& cacheFolder) {
    std::lock_guard<std::mutex> guard(pipelineCacheMutex_);
    pipelineCachePath_ = VulkanCachePath(cacheFolder, "pipelines", "pipelines " + deviceTag_);
    std::vector<uint8_t> blob;
    if (ReadVulkanCacheFile(pipelineCachePath_, "pipelines " + deviceTag_, blob)) {
        VkPipelineCacheHeaderVersionOne header{};
        if (blob.size() >= sizeof(header)) std::memcpy(&header, blob.data(), sizeof(header));
        const bool matches = blob.size() >= sizeof(header) && header.headerSize >= sizeof(header) &&
                             header.headerSize <= blob.size() &&
                             header.headerVersion == VK_PIPELINE_CACHE_HEADER_VERSION_ONE &&
                             header.vendorID == vendorId_ && header.deviceID == deviceId_ &&
                             std::memcmp(header.pipelineCacheUUID, pipelineCacheUuid_, VK_UUID_SIZE) == 0;
        if (!matches) blob.clear();
    }
    if (!blob.empty()) {
        VkPipelineCacheCreateInfo info{VK_STRUCTURE_TYPE_PIPELINE_CACHE_CREATE_INFO};
        info.initialDataSize = blob.size();
        info.pInitialData = blob.data();
        VkPipelineCache loaded = VK_NULL_HANDLE;
        const bool created = vkCreatePipelineCache(device_, &info, nullptr, &loaded) == VK_SUCCESS;
        if (!created || vkMergePipelineCaches(device_, pipelineCache_, 1, &loaded) != VK_SUCCESS)
            blob.clear();  // the driver refused the data: the cache keeps what it had
        if (created) vkDestroyPipelineCache(device_, loaded, nullptr);
    }
    pipelineCacheLoadedBytes_ = blob.size();
    pipelineCacheSavedBytes_ = blob.size();
}

std::size_t VulkanContext::PipelineCacheLoadedBytes() const {
    std::lock_guard<std::mutex> guard(pipelineCacheMutex_);
    return pipelineCacheLoadedBytes_;
}

void VulkanContext::SavePipelineCache() {
    std::lock_guard<std::mutex> guard(pipelineCacheMutex_);
    if (pipelineCache_ == VK_NULL_HANDLE || pipelineCachePath_.empty()) return;
    std::size_t bytes = 0;
    if (vkGetPipelineCacheData(device_, pipelineCache_, &bytes, nullptr) != VK_SUCCESS || bytes == 0) return;
    if (bytes == pipelineCacheSavedBytes_) return;  // nothing new since the load or the last save
    std::vector<uint8_t> blob(bytes);
    const VkResult result = vkGetPipelineCacheData(device_, pipelineCache_, &bytes, blob.data());
    if (result != VK_SUCCESS) return;  // VK_INCOMPLETE: it grew meanwhile; a later save writes it
    blob.resize(bytes);
    if (WriteVulkanCacheFile(pipelineCachePath_, "pipelines " + deviceTag_, blob.data(), blob.size(),
                             cacheBudgetBytes_))
        pipelineCacheSavedBytes_ = bytes;
}

void VulkanContext::DestroyKernel(ComputeKernel& kernel) {
    if (kernel.pipeline) vkDestroyPipeline(device_, kernel.pipeline, nullptr);
    if (kernel.layout) vkDestroyPipelineLayout(device_, kernel.layout, nullptr);
    if (kernel.setLayout) vkDestroyDescriptorSetLayout(device_, kernel.setLayout, nullptr);
    kernel = {};
}

uint32_t VulkanContext::MemoryType(uint32_t allowed, MemoryUse use) const {
    const std::vector<uint32_t> types = MemoryTypes(allowed, use, 0);
    if (types.empty()) throw std::runtime_error("Vulkan: no memory type for a buffer");
    return types.front();
}

std::vector<uint32_t> VulkanContext::MemoryTypes(uint32_t allowed, MemoryUse use, VkDeviceSize bytes) const {
    // Preferences in order: the memory types that have all of one set's flags, on a heap large
    // enough for `bytes`, then those of the next set. Upload's device-local and host-visible
    // memory is often a 256 MiB window (no resizable BAR): a larger buffer, or one that no
    // longer fits there, takes the next type (CreateBuffer).
    std::vector<VkMemoryPropertyFlags> wanted;
    const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    switch (use) {
        case MemoryUse::Device: wanted = {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0}; break;
        case MemoryUse::Upload: wanted = {host | VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, host}; break;
        case MemoryUse::Readback: wanted = {host | VK_MEMORY_PROPERTY_HOST_CACHED_BIT, host}; break;
    }
    std::vector<uint32_t> types;
    for (VkMemoryPropertyFlags flags : wanted)
        for (uint32_t t = 0; t < memory_.memoryTypeCount; ++t) {
            const VkMemoryType& type = memory_.memoryTypes[t];
            if (!(allowed & (1u << t)) || (type.propertyFlags & flags) != flags) continue;
            if (memory_.memoryHeaps[type.heapIndex].size < bytes) continue;
            if (std::find(types.begin(), types.end(), t) == types.end()) types.push_back(t);
        }
    return types;
}

VulkanBuffer VulkanContext::CreateBuffer(VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use) {
    VulkanBuffer b;
    b.size = size;
    VkBufferCreateInfo info{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    info.size = std::max<VkDeviceSize>(size, 16);
    info.usage = usage;
    info.sharingMode = VK_SHARING_MODE_EXCLUSIVE;
    CheckVulkan(vkCreateBuffer(device_, &info, nullptr, &b.buffer), "vkCreateBuffer");
    VkMemoryRequirements requirements;
    vkGetBufferMemoryRequirements(device_, b.buffer, &requirements);
    VkMemoryAllocateInfo allocate{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    allocate.allocationSize = requirements.size;
    // Acceleration-structure inputs, scratch and storage, and shader binding tables are
    // reached by device address.
    VkMemoryAllocateFlagsInfo addressed{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_FLAGS_INFO};
    addressed.flags = VK_MEMORY_ALLOCATE_DEVICE_ADDRESS_BIT;
    if (usage & VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT) allocate.pNext = &addressed;
    // The preferred memory type first; where it is full (a small device-local window), the next.
    VkResult result = VK_ERROR_OUT_OF_DEVICE_MEMORY;
    for (uint32_t type : MemoryTypes(requirements.memoryTypeBits, use, requirements.size)) {
        allocate.memoryTypeIndex = type;
        result = vkAllocateMemory(device_, &allocate, nullptr, &b.memory);
        if (result == VK_SUCCESS) break;
    }
    if (result != VK_SUCCESS) {
        vkDestroyBuffer(device_, b.buffer, nullptr);
        ThrowInput("render.backend = \"vulkan\": {} cannot allocate {} MiB more (VkResult {}); fewer points, a "
                   "smaller grid or fewer recording planes (hologram.wrp)",
                   deviceName_, (requirements.size + (1u << 20) - 1) >> 20, int(result));
    }
    CheckVulkan(vkBindBufferMemory(device_, b.buffer, b.memory, 0), "vkBindBufferMemory");
    const VkMemoryPropertyFlags flags = memory_.memoryTypes[allocate.memoryTypeIndex].propertyFlags;
    b.hostVisible = (flags & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) != 0;
    if (use != MemoryUse::Device) {
        HOLO_CHECK(b.hostVisible);
        CheckVulkan(vkMapMemory(device_, b.memory, 0, VK_WHOLE_SIZE, 0, &b.mapped), "vkMapMemory");
    }
    return b;
}

void VulkanContext::DestroyBuffer(VulkanBuffer& b) {
    if (b.buffer) vkDestroyBuffer(device_, b.buffer, nullptr);
    if (b.memory) vkFreeMemory(device_, b.memory, nullptr);  // unmaps too
    b = {};
}

CommandSlot VulkanContext::CreateCommandSlot(uint32_t timestamps) {
    CommandSlot slot;
    try {
        VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
        poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        poolInfo.queueFamilyIndex = queueFamily_;
        CheckVulkan(vkCreateCommandPool(device_, &poolInfo, nullptr, &slot.pool), "vkCreateCommandPool");
        VkCommandBufferAllocateInfo commandInfo{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
        commandInfo.commandPool = slot.pool;
        commandInfo.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
        commandInfo.commandBufferCount = 1;
        CheckVulkan(vkAllocateCommandBuffers(device_, &commandInfo, &slot.commands), "vkAllocateCommandBuffers");
        VkFenceCreateInfo fenceInfo{VK_STRUCTURE_TYPE_FENCE_CREATE_INFO};
        CheckVulkan(vkCreateFence(device_, &fenceInfo, nullptr, &slot.fence), "vkCreateFence");
        if (HasTimestamps() && timestamps > 0) {
            VkQueryPoolCreateInfo queryInfo{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
            queryInfo.queryType = VK_QUERY_TYPE_TIMESTAMP;
            queryInfo.queryCount = timestamps;
            CheckVulkan(vkCreateQueryPool(device_, &queryInfo, nullptr, &slot.queries), "vkCreateQueryPool");
            slot.timestamps = timestamps;
        }
    } catch (...) {
        DestroyCommandSlot(slot);
        throw;
    }
    return slot;
}

void VulkanContext::DestroyCommandSlot(CommandSlot& slot) {
    if (slot.queries) vkDestroyQueryPool(device_, slot.queries, nullptr);
    if (slot.fence) vkDestroyFence(device_, slot.fence, nullptr);
    if (slot.pool) vkDestroyCommandPool(device_, slot.pool, nullptr);  // frees the command buffer
    slot = {};
}

void VulkanContext::BeginCommands(CommandSlot& slot) {
    CheckVulkan(vkResetCommandBuffer(slot.commands, 0), "vkResetCommandBuffer");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    CheckVulkan(vkBeginCommandBuffer(slot.commands, &begin), "vkBeginCommandBuffer");
    if (slot.queries) vkCmdResetQueryPool(slot.commands, slot.queries, 0, slot.timestamps);
    // After every command submitted before on the queue (an execution dependency, which is
    // all a later write needs): the frame's joined preparation may still read the points this
    // submission's rays overwrite (HoldFramePointsReader).
    vkCmdPipelineBarrier(slot.commands, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, VK_PIPELINE_STAGE_ALL_COMMANDS_BIT, 0, 0,
                         nullptr, 0, nullptr, 0, nullptr);
}

void VulkanContext::WaitForFramePointsReader() {
    std::lock_guard<std::mutex> guard(framePointsMutex_);
    if (framePointsReader_)
        CheckVulkan(vkWaitForFences(device_, 1, &framePointsReader_, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    framePointsReader_ = VK_NULL_HANDLE;
}

void VulkanContext::SubmitCommands(CommandSlot& slot, bool wait) {
    CheckVulkan(vkEndCommandBuffer(slot.commands), "vkEndCommandBuffer");
    {
        std::lock_guard<std::mutex> guard(queueMutex_);
        VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
        submit.commandBufferCount = 1;
        submit.pCommandBuffers = &slot.commands;
        CheckVulkan(vkQueueSubmit(queue_, 1, &submit, slot.fence), "vkQueueSubmit");
    }
    if (wait) WaitCommands(slot);
}

void VulkanContext::WaitCommands(CommandSlot& slot) {
    CheckVulkan(vkWaitForFences(device_, 1, &slot.fence, VK_TRUE, UINT64_MAX), "vkWaitForFences");
    CheckVulkan(vkResetFences(device_, 1, &slot.fence), "vkResetFences");
}

double VulkanContext::TimestampMs(const CommandSlot& slot, uint32_t from, uint32_t to) const {
    HOLO_CHECK(slot.queries && from < slot.timestamps && to < slot.timestamps);
    uint64_t ticks[2];
    CheckVulkan(vkGetQueryPoolResults(device_, slot.queries, from, 1, sizeof(uint64_t), &ticks[0], sizeof(uint64_t),
                                      VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
                "vkGetQueryPoolResults");
    CheckVulkan(vkGetQueryPoolResults(device_, slot.queries, to, 1, sizeof(uint64_t), &ticks[1], sizeof(uint64_t),
                                      VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT),
                "vkGetQueryPoolResults");
    return double(ticks[1] - ticks[0]) * double(timestampPeriod_) * 1e-6;
}

VkCommandBuffer VulkanContext::BeginOneOff() {
    VkCommandBufferAllocateInfo allocate{VK_STRUCTURE_TYPE_COMMAND_BUFFER_ALLOCATE_INFO};
    allocate.commandPool = commandPool_;
    allocate.level = VK_COMMAND_BUFFER_LEVEL_PRIMARY;
    allocate.commandBufferCount = 1;
    VkCommandBuffer commands;
    CheckVulkan(vkAllocateCommandBuffers(device_, &allocate, &commands), "vkAllocateCommandBuffers");
    VkCommandBufferBeginInfo begin{VK_STRUCTURE_TYPE_COMMAND_BUFFER_BEGIN_INFO};
    begin.flags = VK_COMMAND_BUFFER_USAGE_ONE_TIME_SUBMIT_BIT;
    vkBeginCommandBuffer(commands, &begin);
    return commands;
}

void VulkanContext::EndOneOff(VkCommandBuffer commands) {
    vkEndCommandBuffer(commands);
    VkSubmitInfo submit{VK_STRUCTURE_TYPE_SUBMIT_INFO};
    submit.commandBufferCount = 1;
    submit.pCommandBuffers = &commands;
    const VkResult result = vkQueueSubmit(queue_, 1, &submit, VK_NULL_HANDLE);
    if (result == VK_SUCCESS) vkQueueWaitIdle(queue_);
    vkFreeCommandBuffers(device_, commandPool_, 1, &commands);
    CheckVulkan(result, "vkQueueSubmit");
}

}  // namespace holo
