#include "holo/gpu/vulkan_accel.h"

#include <algorithm>
#include <cstring>

#include "holo/util/error.h"

namespace holo {
namespace {

constexpr VkBufferUsageFlags kBuildInput =
    VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_BUILD_INPUT_READ_ONLY_BIT_KHR |
    VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
constexpr VkBufferUsageFlags kStorage =
    VK_BUFFER_USAGE_ACCELERATION_STRUCTURE_STORAGE_BIT_KHR | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;
constexpr VkBufferUsageFlags kScratch =
    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT;

// Between the two levels' builds (and before the rays read the top level).
void BuildBarrier(VkCommandBuffer commands) {
    VkMemoryBarrier barrier{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    barrier.srcAccessMask = VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR;
    barrier.dstAccessMask =
        VK_ACCESS_ACCELERATION_STRUCTURE_READ_BIT_KHR | VK_ACCESS_ACCELERATION_STRUCTURE_WRITE_BIT_KHR;
    vkCmdPipelineBarrier(
        commands, VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR,
        VK_PIPELINE_STAGE_ACCELERATION_STRUCTURE_BUILD_BIT_KHR | VK_PIPELINE_STAGE_RAY_TRACING_SHADER_BIT_KHR,
        0, 1, &barrier, 0, nullptr, 0, nullptr);
}

}  // namespace

VulkanAccel::VulkanAccel(VulkanContext& context, const Scene& scene) : context_(context) {
    HOLO_CHECK(context.HasRayTracing());
    try {
        Upload(scene);
        Build(false);
    } catch (...) {
        Release();
        throw;
    }
}

VulkanAccel::~VulkanAccel() { Release(); }

void VulkanAccel::Update(const Scene& scene) {
    const bool sameTriangles = scene.VertexCount() == vertexCount_ && scene.indices == sceneIndices_;
    if (!sameTriangles) {
        Release();
        Upload(scene);
        Build(false);
        return;
    }
    // The same triangles: new vertex positions, the bottom level refitted in place.
    std::memcpy(vertices_.mapped, scene.positions.data(), vertexCount_ * 3 * sizeof(float));
    Build(true);
}

void VulkanAccel::Upload(const Scene& scene) {
    scene.Validate();
    vertexCount_ = scene.VertexCount();
    triangles_ = scene.TriangleCount();
    sceneIndices_ = scene.indices;
    // Build inputs in host-visible memory that the device reads by address.
    vertices_ = context_.CreateBuffer(vertexCount_ * 3 * sizeof(float), kBuildInput, MemoryUse::Upload);
    std::memcpy(vertices_.mapped, scene.positions.data(), vertexCount_ * 3 * sizeof(float));
    indices_ = context_.CreateBuffer(scene.indices.size() * sizeof(uint32_t), kBuildInput, MemoryUse::Upload);
    std::memcpy(indices_.mapped, scene.indices.data(), scene.indices.size() * sizeof(uint32_t));
    instance_ =
        context_.CreateBuffer(sizeof(VkAccelerationStructureInstanceKHR), kBuildInput, MemoryUse::Upload);
}

void VulkanAccel::Build(bool refit) {
    const RayTracingFunctions& rt = context_.Rt();
    VkDevice device = context_.Device();

    // Bottom level: the triangles, opaque (occlusion rays take any hit), no face culling.
    VkAccelerationStructureGeometryKHR triangles{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_KHR};
    triangles.geometryType = VK_GEOMETRY_TYPE_TRIANGLES_KHR;
    triangles.flags = VK_GEOMETRY_OPAQUE_BIT_KHR;
    VkAccelerationStructureGeometryTrianglesDataKHR& data = triangles.geometry.triangles;
    data = {VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_TRIANGLES_DATA_KHR};
    data.vertexFormat = VK_FORMAT_R32G32B32_SFLOAT;
    data.vertexData.deviceAddress = context_.BufferAddress(vertices_);
    data.vertexStride = 3 * sizeof(float);
    data.maxVertex = uint32_t(vertexCount_ - 1);
    data.indexType = VK_INDEX_TYPE_UINT32;
    data.indexData.deviceAddress = context_.BufferAddress(indices_);

    // Top level: one instance of the bottom level, identity transform.
    VkAccelerationStructureGeometryKHR instances{VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_KHR};
    instances.geometryType = VK_GEOMETRY_TYPE_INSTANCES_KHR;
    instances.flags = VK_GEOMETRY_OPAQUE_BIT_KHR;
    instances.geometry.instances = {VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_GEOMETRY_INSTANCES_DATA_KHR};
    instances.geometry.instances.data.deviceAddress = context_.BufferAddress(instance_);

    VkAccelerationStructureBuildGeometryInfoKHR infos[2];
    const VkAccelerationStructureGeometryKHR* geometries[2] = {&triangles, &instances};
    const uint32_t primitives[2] = {uint32_t(triangles_), 1};
    const VkAccelerationStructureTypeKHR types[2] = {VK_ACCELERATION_STRUCTURE_TYPE_BOTTOM_LEVEL_KHR,
                                                     VK_ACCELERATION_STRUCTURE_TYPE_TOP_LEVEL_KHR};
    Level* levels[2] = {&bottom_, &top_};
    VkDeviceSize scratchBytes = 0;
    VkDeviceSize scratchOffsets[2];
    const VkDeviceSize alignment = context_.ScratchAlignment();
    for (int k = 0; k < 2; ++k) {
        VkAccelerationStructureBuildGeometryInfoKHR& info = infos[k];
        info = {VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_GEOMETRY_INFO_KHR};
        info.type = types[k];
        // The bottom level may be refitted; the top level (one instance) is rebuilt each time.
        const bool update = refit && k == 0;
        info.flags = k == 0 ? VK_BUILD_ACCELERATION_STRUCTURE_PREFER_FAST_TRACE_BIT_KHR |
                                  VK_BUILD_ACCELERATION_STRUCTURE_ALLOW_UPDATE_BIT_KHR
                            : VK_BUILD_ACCELERATION_STRUCTURE_PREFER_FAST_TRACE_BIT_KHR;
        info.mode = update ? VK_BUILD_ACCELERATION_STRUCTURE_MODE_UPDATE_KHR
                           : VK_BUILD_ACCELERATION_STRUCTURE_MODE_BUILD_KHR;
        info.geometryCount = 1;
        info.pGeometries = geometries[k];
        VkAccelerationStructureBuildSizesInfoKHR sizes{
            VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_BUILD_SIZES_INFO_KHR};
        rt.getBuildSizes(device, VK_ACCELERATION_STRUCTURE_BUILD_TYPE_DEVICE_KHR, &info, &primitives[k],
                         &sizes);
        Level& level = *levels[k];
        if (!update) {
            if (level.handle) rt.destroyAccelerationStructure(device, level.handle, nullptr);
            context_.DestroyBuffer(level.storage);
            level.handle = VK_NULL_HANDLE;
            level.storage =
                context_.CreateBuffer(sizes.accelerationStructureSize, kStorage, MemoryUse::Device);
            VkAccelerationStructureCreateInfoKHR create{
                VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_CREATE_INFO_KHR};
            create.buffer = level.storage.buffer;
            create.size = sizes.accelerationStructureSize;
            create.type = types[k];
            CheckVulkan(rt.createAccelerationStructure(device, &create, nullptr, &level.handle),
                        "vkCreateAccelerationStructureKHR");
        }
        info.srcAccelerationStructure = update ? level.handle : VK_NULL_HANDLE;
        info.dstAccelerationStructure = level.handle;
        scratchOffsets[k] = scratchBytes;
        const VkDeviceSize need = update ? sizes.updateScratchSize : sizes.buildScratchSize;
        scratchBytes += (need + alignment - 1) / alignment * alignment;
        if (k == 0) {
            // The instance needs the bottom level's address, known once it exists.
            VkAccelerationStructureDeviceAddressInfoKHR address{
                VK_STRUCTURE_TYPE_ACCELERATION_STRUCTURE_DEVICE_ADDRESS_INFO_KHR};
            address.accelerationStructure = bottom_.handle;
            VkAccelerationStructureInstanceKHR instance{};
            instance.transform.matrix[0][0] = instance.transform.matrix[1][1] =
                instance.transform.matrix[2][2] = 1.0f;
            instance.mask = 0xff;
            instance.flags = VK_GEOMETRY_INSTANCE_TRIANGLE_FACING_CULL_DISABLE_BIT_KHR;
            instance.accelerationStructureReference = rt.getAccelerationStructureAddress(device, &address);
            std::memcpy(instance_.mapped, &instance, sizeof(instance));
        }
    }
    if (!scratch_.buffer || scratch_.size < scratchBytes + alignment) {
        context_.DestroyBuffer(scratch_);
        scratch_ = context_.CreateBuffer(scratchBytes + alignment, kScratch, MemoryUse::Device);
    }
    const VkDeviceAddress scratchBase =
        (context_.BufferAddress(scratch_) + alignment - 1) / alignment * alignment;
    for (int k = 0; k < 2; ++k) infos[k].scratchData.deviceAddress = scratchBase + scratchOffsets[k];

    context_.SubmitAndWait([&](VkCommandBuffer commands) {
        for (int k = 0; k < 2; ++k) {
            VkAccelerationStructureBuildRangeInfoKHR range{primitives[k], 0, 0, 0};
            const VkAccelerationStructureBuildRangeInfoKHR* ranges = &range;
            rt.cmdBuild(commands, 1, &infos[k], &ranges);
            BuildBarrier(commands);
        }
    });
    (refit ? refits_ : builds_) += 1;
}

void VulkanAccel::Release() {
    VkDevice device = context_.Device();
    for (Level* level : {&bottom_, &top_}) {
        if (level->handle) context_.Rt().destroyAccelerationStructure(device, level->handle, nullptr);
        context_.DestroyBuffer(level->storage);
        level->handle = VK_NULL_HANDLE;
    }
    for (VulkanBuffer* b : {&vertices_, &indices_, &instance_, &scratch_}) context_.DestroyBuffer(*b);
}

}  // namespace holo
