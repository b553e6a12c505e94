#include "holo/gpu/vulkan_mesh_splat.h"

#include <fmt/format.h>

#include <algorithm>
#include <cstring>

#include "holo/gpu/gpu_disk.h"
#include "holo/gpu/shaders/diskfan.spv.h"
#include "holo/gpu/shaders/diskpixel.spv.h"
#include "holo/gpu/vulkan_disk_cache.h"
#include "holo/splat/fragment_math.h"
#include "holo/util/error.h"

namespace holo {
namespace {

constexpr int kTile = HOLO_SPLAT_TILE;
constexpr uint32_t kDisksPerGroup = HOLO_FAN_DISKS;
constexpr VkFormat kFormat = VK_FORMAT_R32G32_SFLOAT;
constexpr VkShaderStageFlags kStages = VK_SHADER_STAGE_MESH_BIT_EXT | VK_SHADER_STAGE_FRAGMENT_BIT;

// diskfan.glsl's push constants.
struct FanPush {
    int32_t gridWidth, gridHeight, tilesX, tileCount;
    uint32_t draw, spare, slot;
    int32_t fastTrig;
    double cot1, cot2, cot3;
};
static_assert(sizeof(FanPush) == 56);

[[noreturn]] void Unsupported(const std::string& why) {
    ThrowInput("render.splat = \"mesh\": {} (docs/gpu.md \"The mesh path\"; \"compute\" runs on any device)", why);
}

VkShaderModule Module(VkDevice device, const uint32_t* code, std::size_t bytes) {
    VkShaderModuleCreateInfo info{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    info.codeSize = bytes;
    info.pCode = code;
    VkShaderModule module;
    CheckVulkan(vkCreateShaderModule(device, &info, nullptr, &module), "vkCreateShaderModule");
    return module;
}

}  // namespace

void RequireMeshSplat(const VulkanContext& context) {
    if (!context.MeshShaderProblem().empty()) Unsupported(context.MeshShaderProblem());
}

uint32_t MeshDrawDisks() {
    // 65535 workgroups a draw: the least maxMeshWorkGroupCount[0] the extension allows.
    return uint32_t(EnvironmentNumber("HOLO_VULKAN_MESH_DRAW_DISKS", HOLO_FAN_CHUNK, 1, HOLO_FAN_CHUNK,
                                      "a number of disks", fmt::format("from 1 to {}", HOLO_FAN_CHUNK)));
}

MeshSplat::MeshSplat(VulkanContext& context, int width, int height, std::size_t slots)
    : context_(context), width_(width), height_(height), slots_(slots) {
    RequireMeshSplat(context);
    tilesX_ = (width + kTile - 1) / kTile;
    tileCount_ = tilesX_ * ((height + kTile - 1) / kTile);
    VkPhysicalDeviceProperties properties;
    vkGetPhysicalDeviceProperties(context.PhysicalDevice(), &properties);
    const VkPhysicalDeviceLimits& limits = properties.limits;
    if (uint32_t(width) > limits.maxFramebufferWidth || uint32_t(height) > limits.maxFramebufferHeight ||
        uint32_t(width) > limits.maxImageDimension2D || uint32_t(height) > limits.maxImageDimension2D ||
        slots > limits.maxImageArrayLayers)
        Unsupported(fmt::format("the WRP grid {} x {} ({} planes) exceeds the device's framebuffer ({} x {}, {} layers)",
                                width, height, slots, limits.maxFramebufferWidth, limits.maxFramebufferHeight,
                                limits.maxImageArrayLayers));
    VkDevice device = context.Device();
    try {
        // The attachment: one layer per slot.
        VkImageCreateInfo imageInfo{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
        imageInfo.imageType = VK_IMAGE_TYPE_2D;
        imageInfo.format = kFormat;
        imageInfo.extent = {uint32_t(width), uint32_t(height), 1};
        imageInfo.mipLevels = 1;
        imageInfo.arrayLayers = uint32_t(slots);
        imageInfo.samples = VK_SAMPLE_COUNT_1_BIT;
        imageInfo.tiling = VK_IMAGE_TILING_OPTIMAL;
        imageInfo.usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | VK_IMAGE_USAGE_TRANSFER_SRC_BIT;
        imageInfo.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
        CheckVulkan(vkCreateImage(device, &imageInfo, nullptr, &image_), "vkCreateImage");
        VkMemoryRequirements requirements;
        vkGetImageMemoryRequirements(device, image_, &requirements);
        VkMemoryAllocateInfo allocate{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
        allocate.allocationSize = requirements.size;
        allocate.memoryTypeIndex = context.MemoryTypeFor(requirements.memoryTypeBits, MemoryUse::Device);
        CheckVulkan(vkAllocateMemory(device, &allocate, nullptr, &imageMemory_), "vkAllocateMemory");
        CheckVulkan(vkBindImageMemory(device, image_, imageMemory_, 0), "vkBindImageMemory");
        for (std::size_t s = 0; s < slots; ++s) {
            VkImageViewCreateInfo viewInfo{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
            viewInfo.image = image_;
            viewInfo.viewType = VK_IMAGE_VIEW_TYPE_2D;
            viewInfo.format = kFormat;
            viewInfo.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, uint32_t(s), 1};
            VkImageView view;
            CheckVulkan(vkCreateImageView(device, &viewInfo, nullptr, &view), "vkCreateImageView");
            views_.push_back(view);
        }

        // Descriptors: the disks, the draw list, the fragment counters, the draws' ranges.
        VkDescriptorSetLayoutBinding bindings[4];
        for (uint32_t b = 0; b < 4; ++b)
            bindings[b] = {b, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, kStages, nullptr};
        VkDescriptorSetLayoutCreateInfo setInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
        setInfo.bindingCount = 4;
        setInfo.pBindings = bindings;
        CheckVulkan(vkCreateDescriptorSetLayout(device, &setInfo, nullptr, &setLayout_), "vkCreateDescriptorSetLayout");
        VkPushConstantRange push{kStages, 0, sizeof(FanPush)};
        VkPipelineLayoutCreateInfo layoutInfo{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
        layoutInfo.setLayoutCount = 1;
        layoutInfo.pSetLayouts = &setLayout_;
        layoutInfo.pushConstantRangeCount = 1;
        layoutInfo.pPushConstantRanges = &push;
        CheckVulkan(vkCreatePipelineLayout(device, &layoutInfo, nullptr, &layout_), "vkCreatePipelineLayout");
        VkDescriptorPoolSize poolSize{VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 4};
        VkDescriptorPoolCreateInfo poolInfo{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
        poolInfo.maxSets = 1;
        poolInfo.poolSizeCount = 1;
        poolInfo.pPoolSizes = &poolSize;
        CheckVulkan(vkCreateDescriptorPool(device, &poolInfo, nullptr, &pool_), "vkCreateDescriptorPool");
        VkDescriptorSetAllocateInfo allocateSet{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
        allocateSet.descriptorPool = pool_;
        allocateSet.descriptorSetCount = 1;
        allocateSet.pSetLayouts = &setLayout_;
        CheckVulkan(vkAllocateDescriptorSets(device, &allocateSet, &set_), "vkAllocateDescriptorSets");

        // The pipeline: mesh and fragment stages, no vertex input; additive blending of (re, im).
        VkShaderModule mesh = Module(device, kDiskfanSpirv, sizeof(kDiskfanSpirv));
        VkShaderModule fragment = Module(device, kDiskpixelSpirv, sizeof(kDiskpixelSpirv));
        VkPipelineShaderStageCreateInfo stages[2] = {{VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO},
                                                     {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO}};
        stages[0].stage = VK_SHADER_STAGE_MESH_BIT_EXT;
        stages[0].module = mesh;
        stages[0].pName = "main";
        stages[1].stage = VK_SHADER_STAGE_FRAGMENT_BIT;
        stages[1].module = fragment;
        stages[1].pName = "main";
        const VkViewport viewport{0.0f, 0.0f, float(width), float(height), 0.0f, 1.0f};
        const VkRect2D scissor{{0, 0}, {uint32_t(width), uint32_t(height)}};
        VkPipelineViewportStateCreateInfo viewportState{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
        viewportState.viewportCount = 1;
        viewportState.pViewports = &viewport;
        viewportState.scissorCount = 1;
        viewportState.pScissors = &scissor;
        VkPipelineRasterizationStateCreateInfo raster{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
        raster.polygonMode = VK_POLYGON_MODE_FILL;
        raster.cullMode = VK_CULL_MODE_NONE;
        raster.lineWidth = 1.0f;
        VkPipelineMultisampleStateCreateInfo multisample{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
        multisample.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
        VkPipelineColorBlendAttachmentState blend{};
        blend.blendEnable = VK_TRUE;
        blend.srcColorBlendFactor = blend.dstColorBlendFactor = VK_BLEND_FACTOR_ONE;
        blend.srcAlphaBlendFactor = blend.dstAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
        blend.colorBlendOp = blend.alphaBlendOp = VK_BLEND_OP_ADD;
        blend.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT;
        VkPipelineColorBlendStateCreateInfo blendState{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
        blendState.attachmentCount = 1;
        blendState.pAttachments = &blend;
        VkPipelineRenderingCreateInfo rendering{VK_STRUCTURE_TYPE_PIPELINE_RENDERING_CREATE_INFO};
        rendering.colorAttachmentCount = 1;
        rendering.pColorAttachmentFormats = &kFormat;
        VkGraphicsPipelineCreateInfo pipelineInfo{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
        pipelineInfo.pNext = &rendering;
        pipelineInfo.stageCount = 2;
        pipelineInfo.pStages = stages;
        pipelineInfo.pViewportState = &viewportState;
        pipelineInfo.pRasterizationState = &raster;
        pipelineInfo.pMultisampleState = &multisample;
        pipelineInfo.pColorBlendState = &blendState;
        pipelineInfo.layout = layout_;
        const VkResult result = vkCreateGraphicsPipelines(device, context.PipelineCache(), 1, &pipelineInfo, nullptr, &pipeline_);
        vkDestroyShaderModule(device, mesh, nullptr);
        vkDestroyShaderModule(device, fragment, nullptr);
        CheckVulkan(result, "vkCreateGraphicsPipelines");
    } catch (...) {
        Release();
        throw;
    }
}

MeshSplat::~MeshSplat() { Release(); }

void MeshSplat::Release() {
    VkDevice device = context_.Device();
    if (pipeline_) vkDestroyPipeline(device, pipeline_, nullptr);
    if (pool_) vkDestroyDescriptorPool(device, pool_, nullptr);
    if (layout_) vkDestroyPipelineLayout(device, layout_, nullptr);
    if (setLayout_) vkDestroyDescriptorSetLayout(device, setLayout_, nullptr);
    for (VkImageView view : views_) vkDestroyImageView(device, view, nullptr);
    if (image_) vkDestroyImage(device, image_, nullptr);
    if (imageMemory_) vkFreeMemory(device, imageMemory_, nullptr);
    context_.DestroyBuffer(drawList_);
    context_.DestroyBuffer(hostRanges_);
    pipeline_ = VK_NULL_HANDLE;
    pool_ = VK_NULL_HANDLE;
    layout_ = VK_NULL_HANDLE;
    setLayout_ = VK_NULL_HANDLE;
    views_.clear();
    image_ = VK_NULL_HANDLE;
    imageMemory_ = VK_NULL_HANDLE;
}

void MeshSplat::Record(VkCommandBuffer commands, const VulkanBuffer& disks, const std::vector<uint32_t>& slot,
                       bool fastTrig, const VulkanBuffer& fragments, const VulkanBuffer& planes) {
    // The draw list: a counting sort of the disks by slot, point order kept within a slot.
    std::vector<uint32_t> first(slots_ + 1, 0u);
    for (uint32_t s : slot)
        if (s < slots_) ++first[s + 1];
    for (std::size_t s = 0; s < slots_; ++s) first[s + 1] += first[s];
    const std::size_t listed = first[slots_];
    if (!drawList_.buffer || drawList_.size < std::max<std::size_t>(listed, 1) * sizeof(uint32_t)) {
        std::size_t capacity = drawList_.buffer ? drawList_.size / sizeof(uint32_t) : 1024;
        while (capacity < listed) capacity *= 2;
        context_.DestroyBuffer(drawList_);
        drawList_ = context_.CreateBuffer(VkDeviceSize(capacity * sizeof(uint32_t)), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT,
                                          MemoryUse::Upload);
    }
    {
        auto* list = static_cast<uint32_t*>(drawList_.mapped);
        std::vector<uint32_t> cursor(first.begin(), first.end() - 1);
        for (std::size_t i = 0; i < slot.size(); ++i)
            if (slot[i] < slots_) list[cursor[slot[i]]++] = uint32_t(i);
    }
    // The draws: each slot's list in chunks of at most MeshDrawDisks() disks, their ranges uploaded.
    const uint32_t chunk = MeshDrawDisks();
    draws_.assign(1, 0u);
    drawGroups_.clear();
    std::vector<uint32_t> ranges;
    for (std::size_t s = 0; s < slots_; ++s) {
        for (uint32_t at = first[s]; at < first[s + 1]; at += chunk) {
            const uint32_t count = std::min(first[s + 1] - at, chunk);
            ranges.insert(ranges.end(), {at, count});
            drawGroups_.push_back((count + kDisksPerGroup - 1) / kDisksPerGroup);
        }
        draws_.push_back(uint32_t(drawGroups_.size()));
    }
    const std::size_t bytes = std::max<std::size_t>(ranges.size(), 2) * sizeof(uint32_t);
    if (!hostRanges_.buffer || hostRanges_.size < bytes) {
        context_.DestroyBuffer(hostRanges_);
        hostRanges_ = context_.CreateBuffer(VkDeviceSize(std::max<std::size_t>(bytes, 256)),
                                            VK_BUFFER_USAGE_STORAGE_BUFFER_BIT, MemoryUse::Upload);
    }
    if (!ranges.empty()) std::memcpy(hostRanges_.mapped, ranges.data(), ranges.size() * sizeof(uint32_t));
    RecordFans(commands, disks, drawList_, hostRanges_, nullptr, fastTrig, fragments, planes);
}

void MeshSplat::RecordIndirect(VkCommandBuffer commands, const VulkanBuffer& disks, const VulkanBuffer& drawList,
                               const VulkanBuffer& ranges, const VulkanBuffer& indirect, uint32_t chunks,
                               bool fastTrig, const VulkanBuffer& fragments, const VulkanBuffer& planes) {
    draws_.assign(slots_ + 1, 0u);
    for (std::size_t s = 0; s <= slots_; ++s) draws_[s] = uint32_t(s) * chunks;
    RecordFans(commands, disks, drawList, ranges, &indirect, fastTrig, fragments, planes);
}

void MeshSplat::RecordFans(VkCommandBuffer commands, const VulkanBuffer& disks, const VulkanBuffer& drawList,
                           const VulkanBuffer& ranges, const VulkanBuffer* indirect, bool fastTrig,
                           const VulkanBuffer& fragments, const VulkanBuffer& planes) {
    VkDescriptorBufferInfo infos[4] = {{disks.buffer, 0, VK_WHOLE_SIZE},
                                       {drawList.buffer, 0, VK_WHOLE_SIZE},
                                       {fragments.buffer, 0, VK_WHOLE_SIZE},
                                       {ranges.buffer, 0, VK_WHOLE_SIZE}};
    VkWriteDescriptorSet writes[4];
    for (uint32_t b = 0; b < 4; ++b) {
        writes[b] = {VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        writes[b].dstSet = set_;
        writes[b].dstBinding = b;
        writes[b].descriptorCount = 1;
        writes[b].descriptorType = VK_DESCRIPTOR_TYPE_STORAGE_BUFFER;
        writes[b].pBufferInfo = &infos[b];
    }
    vkUpdateDescriptorSets(context_.Device(), 4, writes, 0, nullptr);

    // The counters start at zero (the compute splat writes each; here fragments add to them).
    vkCmdFillBuffer(commands, fragments.buffer, 0, VkDeviceSize(slots_ * std::size_t(tileCount_)) * sizeof(uint32_t),
                    0u);
    VkMemoryBarrier cleared{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    cleared.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    cleared.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT;
    VkImageMemoryBarrier toAttachment{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
    toAttachment.srcAccessMask = VK_ACCESS_TRANSFER_READ_BIT;  // the previous frame's copy
    toAttachment.dstAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT | VK_ACCESS_COLOR_ATTACHMENT_READ_BIT;
    toAttachment.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    toAttachment.newLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    toAttachment.srcQueueFamilyIndex = toAttachment.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
    toAttachment.image = image_;
    toAttachment.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, uint32_t(slots_)};
    vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT | VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, 0, 1,
                         &cleared, 0, nullptr, 1, &toAttachment);

    FanPush push{width_, height_, tilesX_, tileCount_, 0, 0, 0, fastTrig ? 1 : 0,
                 kCotEighthPi, kCotQuarterPi, kCotThreeEighthsPi};
    for (std::size_t s = 0; s < slots_; ++s) {
        VkRenderingAttachmentInfo attachment{VK_STRUCTURE_TYPE_RENDERING_ATTACHMENT_INFO};
        attachment.imageView = views_[s];
        attachment.imageLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
        attachment.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;  // slots no disk reaches are zero too
        attachment.storeOp = VK_ATTACHMENT_STORE_OP_STORE;
        attachment.clearValue.color = {{0.0f, 0.0f, 0.0f, 0.0f}};
        VkRenderingInfo rendering{VK_STRUCTURE_TYPE_RENDERING_INFO};
        rendering.renderArea = {{0, 0}, {uint32_t(width_), uint32_t(height_)}};
        rendering.layerCount = 1;
        rendering.colorAttachmentCount = 1;
        rendering.pColorAttachments = &attachment;
        vkCmdBeginRendering(commands, &rendering);
        vkCmdBindPipeline(commands, VK_PIPELINE_BIND_POINT_GRAPHICS, pipeline_);
        vkCmdBindDescriptorSets(commands, VK_PIPELINE_BIND_POINT_GRAPHICS, layout_, 0, 1, &set_, 0, nullptr);
        push.slot = uint32_t(s);
        for (uint32_t draw = draws_[s]; draw < draws_[s + 1]; ++draw) {
            push.draw = draw;
            vkCmdPushConstants(commands, layout_, kStages, 0, sizeof(push), &push);
            if (indirect)  // the workgroups prepare.comp pass 3 wrote
                context_.DrawMeshTasksIndirect()(commands, indirect->buffer,
                                                 VkDeviceSize(draw) * sizeof(VkDrawMeshTasksIndirectCommandEXT), 1,
                                                 sizeof(VkDrawMeshTasksIndirectCommandEXT));
            else
                context_.DrawMeshTasks()(commands, drawGroups_[draw], 1, 1);
        }
        vkCmdEndRendering(commands);
    }

    // Into the planes buffer: layer s at s * width * height values of (re, im), as the compute
    // splat writes them; the counters to the host.
    VkImageMemoryBarrier toCopy = toAttachment;
    toCopy.srcAccessMask = VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT;
    toCopy.dstAccessMask = VK_ACCESS_TRANSFER_READ_BIT;
    toCopy.oldLayout = VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL;
    toCopy.newLayout = VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL;
    VkMemoryBarrier counted{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    counted.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    counted.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT,
                         VK_PIPELINE_STAGE_TRANSFER_BIT | VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &counted, 0, nullptr, 1,
                         &toCopy);
    VkBufferImageCopy region{};
    region.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, uint32_t(slots_)};
    region.imageExtent = {uint32_t(width_), uint32_t(height_), 1};
    vkCmdCopyImageToBuffer(commands, image_, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, planes.buffer, 1, &region);
    VkMemoryBarrier copied{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    copied.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
    copied.dstAccessMask = VK_ACCESS_SHADER_READ_BIT | VK_ACCESS_SHADER_WRITE_BIT | VK_ACCESS_TRANSFER_READ_BIT |
                           VK_ACCESS_TRANSFER_WRITE_BIT;
    vkCmdPipelineBarrier(commands, VK_PIPELINE_STAGE_TRANSFER_BIT,
                         VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 1, &copied, 0,
                         nullptr, 0, nullptr);
}

}  // namespace holo
