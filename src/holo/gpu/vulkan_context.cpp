#include "holo/gpu/vulkan_context.h"

#include <fmt/format.h>

#include <memory>
#include <stdexcept>
#include <vector>

#include "holo/gpu/gpu_disk.h"
#include "holo/gpu/shaders/accumulate.spv.h"
#include "holo/gpu/shaders/embed.spv.h"
#include "holo/gpu/shaders/encode.spv.h"
#include "holo/gpu/shaders/multiply.spv.h"
#include "holo/gpu/shaders/sum.spv.h"
#include "holo/gpu/shaders/splat.spv.h"
#include "holo/util/error.h"

namespace holo {

void CheckVulkan(VkResult result, const char* what) {
    if (result != VK_SUCCESS) throw std::runtime_error(fmt::format("Vulkan: {} failed (VkResult {})", what, int(result)));
}

namespace {

// Why no device could be made, so that later calls fail the same way without retrying.
struct SharedState {
    std::mutex mutex;
    std::unique_ptr<VulkanContext> context;
    std::string failure;
};
SharedState& State() {
    static SharedState state;
    return state;
}

[[noreturn]] void NoDevice(const std::string& why) {
    throw InputError(fmt::format("render.backend = \"vulkan\": {}", why));
}

int DeviceRank(VkPhysicalDeviceType type) {
    switch (type) {
        case VK_PHYSICAL_DEVICE_TYPE_DISCRETE_GPU: return 0;
        case VK_PHYSICAL_DEVICE_TYPE_INTEGRATED_GPU: return 1;
        case VK_PHYSICAL_DEVICE_TYPE_VIRTUAL_GPU: return 2;
        case VK_PHYSICAL_DEVICE_TYPE_CPU: return 3;  // lavapipe: correct, slow
        default: return 4;
    }
}

}  // namespace

VulkanContext& VulkanContext::Shared() {
    SharedState& state = State();
    std::lock_guard<std::mutex> guard(state.mutex);
    if (state.context) return *state.context;
    if (!state.failure.empty()) NoDevice(state.failure);
    try {
        state.context.reset(new VulkanContext());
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

VulkanContext::VulkanContext() {
    // ---- Instance: Vulkan 1.3; validation comes from VK_INSTANCE_LAYERS when asked for.
    VkApplicationInfo app{VK_STRUCTURE_TYPE_APPLICATION_INFO};
    app.pApplicationName = "holo";
    app.apiVersion = VK_API_VERSION_1_3;
    VkInstanceCreateInfo instanceInfo{VK_STRUCTURE_TYPE_INSTANCE_CREATE_INFO};
    instanceInfo.pApplicationInfo = &app;
    VkResult result = vkCreateInstance(&instanceInfo, nullptr, &instance_);
    if (result != VK_SUCCESS)
        NoDevice(fmt::format("no Vulkan 1.3 instance (VkResult {}): is a Vulkan driver installed? (docs/gpu.md)",
                             int(result)));

    // ---- Physical device: a discrete GPU first, lavapipe last; compute queue and float64.
    try {
        uint32_t count = 0;
        vkEnumeratePhysicalDevices(instance_, &count, nullptr);
        std::vector<VkPhysicalDevice> devices(count);
        vkEnumeratePhysicalDevices(instance_, &count, devices.data());
        int bestRank = 99;
        std::string rejected;
        for (VkPhysicalDevice candidate : devices) {
            VkPhysicalDeviceProperties properties;
            vkGetPhysicalDeviceProperties(candidate, &properties);
            VkPhysicalDeviceFeatures features;
            vkGetPhysicalDeviceFeatures(candidate, &features);
            if (properties.apiVersion < VK_API_VERSION_1_3 || !features.shaderFloat64) {
                rejected += fmt::format(" {} (needs Vulkan 1.3 and shaderFloat64);", properties.deviceName);
                continue;
            }
            uint32_t families = 0;
            vkGetPhysicalDeviceQueueFamilyProperties(candidate, &families, nullptr);
            std::vector<VkQueueFamilyProperties> familyProperties(families);
            vkGetPhysicalDeviceQueueFamilyProperties(candidate, &families, familyProperties.data());
            for (uint32_t f = 0; f < families; ++f) {
                if (!(familyProperties[f].queueFlags & VK_QUEUE_COMPUTE_BIT)) continue;
                const int rank = DeviceRank(properties.deviceType);
                if (rank < bestRank) {
                    bestRank = rank;
                    physical_ = candidate;
                    queueFamily_ = f;
                    deviceName_ = properties.deviceName;
                    timestampPeriod_ = properties.limits.timestampPeriod;
                    timestampBits_ = properties.limits.timestampComputeAndGraphics
                                         ? familyProperties[f].timestampValidBits
                                         : 0;
                }
                break;
            }
        }
        if (physical_ == VK_NULL_HANDLE)
            NoDevice(count == 0 ? std::string("no Vulkan device found (docs/gpu.md: mesa-vulkan-drivers gives lavapipe)")
                                : fmt::format("no usable Vulkan device:{}", rejected));
        vkGetPhysicalDeviceMemoryProperties(physical_, &memory_);

        // ---- Device: one compute queue; float64 for the per-row constants of the splat.
        const float priority = 1.0f;
        VkDeviceQueueCreateInfo queueInfo{VK_STRUCTURE_TYPE_DEVICE_QUEUE_CREATE_INFO};
        queueInfo.queueFamilyIndex = queueFamily_;
        queueInfo.queueCount = 1;
        queueInfo.pQueuePriorities = &priority;
        VkPhysicalDeviceFeatures features{};
        features.shaderFloat64 = VK_TRUE;
        VkDeviceCreateInfo deviceInfo{VK_STRUCTURE_TYPE_DEVICE_CREATE_INFO};
        deviceInfo.queueCreateInfoCount = 1;
        deviceInfo.pQueueCreateInfos = &queueInfo;
        deviceInfo.pEnabledFeatures = &features;
        // The mesh splat (render.splat = "mesh"), only where the device has all it needs.
        VkPhysicalDeviceMeshShaderFeaturesEXT meshFeatures{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MESH_SHADER_FEATURES_EXT};
        VkPhysicalDeviceVulkan13Features features13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
        const char* meshExtension = VK_EXT_MESH_SHADER_EXTENSION_NAME;
        meshProblem_ = MeshShaderSupport();
        if (meshProblem_.empty()) {
            meshFeatures.meshShader = meshFeatures.taskShader = VK_TRUE;
            features13.dynamicRendering = VK_TRUE;
            features13.pNext = &meshFeatures;
            meshFeatures.pNext = const_cast<void*>(deviceInfo.pNext);
            deviceInfo.pNext = &features13;
            features.fragmentStoresAndAtomics = VK_TRUE;
            deviceInfo.enabledExtensionCount = 1;
            deviceInfo.ppEnabledExtensionNames = &meshExtension;
        }
        CheckVulkan(vkCreateDevice(physical_, &deviceInfo, nullptr, &device_), "vkCreateDevice");
        vkGetDeviceQueue(device_, queueFamily_, 0, &queue_);
        if (meshProblem_.empty()) {
            drawMeshTasks_ = reinterpret_cast<PFN_vkCmdDrawMeshTasksEXT>(
                vkGetDeviceProcAddr(device_, "vkCmdDrawMeshTasksEXT"));
            if (!drawMeshTasks_) meshProblem_ = fmt::format("the Vulkan driver of {} has no vkCmdDrawMeshTasksEXT", deviceName_);
        }
        VkCommandPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_COMMAND_POOL_CREATE_INFO};
        poolInfo.flags = VK_COMMAND_POOL_CREATE_RESET_COMMAND_BUFFER_BIT;
        poolInfo.queueFamilyIndex = queueFamily_;
        CheckVulkan(vkCreateCommandPool(device_, &poolInfo, nullptr, &commandPool_), "vkCreateCommandPool");

        // ---- The compute kernels; push-constant sizes match the shaders' blocks.
        splat_ = MakeKernel(kSplatSpirv, sizeof(kSplatSpirv), 5, 48);
        multiply_ = MakeKernel(kMultiplySpirv, sizeof(kMultiplySpirv), 2, 4);
        encode_ = MakeKernel(kEncodeSpirv, sizeof(kEncodeSpirv), 3, 32);
        spectrumSum_ = MakeKernel(kSumSpirv, sizeof(kSumSpirv), 3, 20);
        embed_ = MakeKernel(kEmbedSpirv, sizeof(kEmbedSpirv), 2, 32);
        accumulate_ = MakeKernel(kAccumulateSpirv, sizeof(kAccumulateSpirv), 2, 8);
    } catch (...) {
        Release();  // a constructor that throws runs no destructor
        throw;
    }
}

VulkanContext::~VulkanContext() { Release(); }

std::string VulkanContext::MeshShaderSupport() const {
    uint32_t count = 0;
    vkEnumerateDeviceExtensionProperties(physical_, nullptr, &count, nullptr);
    std::vector<VkExtensionProperties> extensions(count);
    vkEnumerateDeviceExtensionProperties(physical_, nullptr, &count, extensions.data());
    bool present = false;
    for (const VkExtensionProperties& e : extensions)
        present = present || std::string(e.extensionName) == VK_EXT_MESH_SHADER_EXTENSION_NAME;
    if (!present) return fmt::format("the Vulkan device {} has no {}", deviceName_, VK_EXT_MESH_SHADER_EXTENSION_NAME);
    VkPhysicalDeviceMeshShaderFeaturesEXT mesh{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MESH_SHADER_FEATURES_EXT};
    VkPhysicalDeviceVulkan13Features features13{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_VULKAN_1_3_FEATURES};
    features13.pNext = &mesh;
    VkPhysicalDeviceFeatures2 features{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_FEATURES_2};
    features.pNext = &features13;
    vkGetPhysicalDeviceFeatures2(physical_, &features);
    VkPhysicalDeviceMeshShaderPropertiesEXT limits{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MESH_SHADER_PROPERTIES_EXT};
    VkPhysicalDeviceProperties2 properties{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2};
    properties.pNext = &limits;
    vkGetPhysicalDeviceProperties2(physical_, &properties);
    VkFormatProperties format;
    vkGetPhysicalDeviceFormatProperties(physical_, VK_FORMAT_R32G32_SFLOAT, &format);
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
    if (!missing.empty()) return fmt::format("the Vulkan device {} lacks {}", deviceName_, missing);
    return "";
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
        if (commandPool_ != VK_NULL_HANDLE) vkDestroyCommandPool(device_, commandPool_, nullptr);
        vkDestroyDevice(device_, nullptr);
        device_ = VK_NULL_HANDLE;
    }
    if (instance_ != VK_NULL_HANDLE) {
        vkDestroyInstance(instance_, nullptr);
        instance_ = VK_NULL_HANDLE;
    }
}

ComputeKernel VulkanContext::MakeKernel(const uint32_t* code, std::size_t bytes, int bindings, uint32_t pushBytes) {
    ComputeKernel kernel;
    kernel.bindings = bindings;
    std::vector<VkDescriptorSetLayoutBinding> layoutBindings(bindings);
    for (int b = 0; b < bindings; ++b) {
        layoutBindings[b] = {};
        layoutBindings[b].binding = uint32_t(b);
        layoutBindings[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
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
    layoutInfo.pushConstantRangeCount = 1;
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
    const VkResult result = vkCreateComputePipelines(device_, VK_NULL_HANDLE, 1, &pipelineInfo, nullptr, &kernel.pipeline);
    vkDestroyShaderModule(device_, module, nullptr);
    CheckVulkan(result, "vkCreateComputePipelines");
    return kernel;
}

void VulkanContext::DestroyKernel(ComputeKernel& kernel) {
    if (kernel.pipeline) vkDestroyPipeline(device_, kernel.pipeline, nullptr);
    if (kernel.layout) vkDestroyPipelineLayout(device_, kernel.layout, nullptr);
    if (kernel.setLayout) vkDestroyDescriptorSetLayout(device_, kernel.setLayout, nullptr);
    kernel = {};
}

uint32_t VulkanContext::MemoryType(uint32_t allowed, MemoryUse use) const {
    // Preferences in order; the first memory type that has all of one set's flags wins.
    std::vector<VkMemoryPropertyFlags> wanted;
    const VkMemoryPropertyFlags host = VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT;
    switch (use) {
        case MemoryUse::Device: wanted = {VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, 0}; break;
        case MemoryUse::Upload: wanted = {host | VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT, host}; break;
        case MemoryUse::Readback: wanted = {host | VK_MEMORY_PROPERTY_HOST_CACHED_BIT, host}; break;
    }
    for (VkMemoryPropertyFlags flags : wanted)
        for (uint32_t t = 0; t < memory_.memoryTypeCount; ++t)
            if ((allowed & (1u << t)) && (memory_.memoryTypes[t].propertyFlags & flags) == flags) return t;
    throw std::runtime_error("Vulkan: no memory type for a buffer");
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
    try {
        allocate.memoryTypeIndex = MemoryType(requirements.memoryTypeBits, use);
    } catch (...) {
        vkDestroyBuffer(device_, b.buffer, nullptr);
        throw;
    }
    const VkResult result = vkAllocateMemory(device_, &allocate, nullptr, &b.memory);
    if (result != VK_SUCCESS) {
        vkDestroyBuffer(device_, b.buffer, nullptr);
        throw std::runtime_error(fmt::format("Vulkan: cannot allocate {} MiB of device memory (VkResult {})",
                                             requirements.size >> 20, int(result)));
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
