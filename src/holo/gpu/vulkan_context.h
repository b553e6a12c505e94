// The process's Vulkan device for the GPU backend (docs/gpu.md): instance, the chosen
// physical device and its compute queue, a command pool, the compute pipelines built from the
// SPIR-V compiled at build time (shaders/*.comp), and buffer helpers. Made once, on first use,
// and shared by every frame backend, like the CPU's SharedPropagator; backends own their
// buffers and free them.
#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "holo/gpu/device_choice.h"

namespace holo {

// A buffer and its own memory. `mapped` is set for host-visible memory (mapped for life).
struct VulkanBuffer {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkDeviceSize size = 0;
    void* mapped = nullptr;
    bool hostVisible = false;
};

// Where a buffer should live.
enum class MemoryUse {
    Device,    // device-local: the WRPs, the transfer functions
    Upload,    // host-visible, written by the host each frame; device-local too where the GPU has it
    Readback,  // host-visible and preferably cached, read by the host each frame
};

// One compute pipeline: its descriptor-set layout (storage buffers 0..bindings-1; binding 0
// the scene's top level for a ray-query kernel), layout with a push-constant range, and the
// pipeline.
struct ComputeKernel {
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
    int bindings = 0;
};

// One ray-tracing pipeline (docs/gpu.md "Rays"): a ray generation and a miss shader, one
// triangle hit group (opaque geometry; with a closest-hit shader, or empty for rays that skip
// closest-hit shading), its
// descriptor-set layout (binding 0 the top-level acceleration structure, 1..bindings-1
// storage buffers) and its shader binding table.
struct RayKernel {
    VkDescriptorSetLayout setLayout = VK_NULL_HANDLE;
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
    VulkanBuffer table;  // the shader binding table
    VkStridedDeviceAddressRegionKHR raygen{}, miss{}, hit{}, callable{};
    int bindings = 0;
};

// What one stream of device work owns: a command pool with one resettable command buffer, a
// fence, and a timestamp query pool (none where the queue has no timestamps).
struct CommandSlot {
    VkCommandPool pool = VK_NULL_HANDLE;
    VkCommandBuffer commands = VK_NULL_HANDLE;
    VkFence fence = VK_NULL_HANDLE;
    VkQueryPool queries = VK_NULL_HANDLE;
    uint32_t timestamps = 0;
};

// The hologram points the device's last projection left in its buffers
// (DeviceRays::ShadeAndProject, FramePoints::deviceCopy), published by the rays so that the
// splat's preparation reads them where they are (docs/gpu.md "Preparation on the device").
struct DeviceFramePoints {
    uint64_t copy = 0;  // FramePoints::deviceCopy; 0: none
    std::size_t count = 0;
    VkBuffer points = VK_NULL_HANDLE;  // GpuProjectedPoint per point
    VkBuffer masks = VK_NULL_HANDLE;   // the occlusion rays' masks of these points, a uint32 each, once cast
    // Where the count is still the device's (the rays' submission not yet waited for): a
    // uint32 at countOffset of countBuffer, `count` its bound; VK_NULL_HANDLE where `count` is it.
    VkBuffer countBuffer = VK_NULL_HANDLE;
    VkDeviceSize countOffset = 0;
};

// scan.comp's push constants: the values scanned, the pass (0, 1, 2), the bound on the offsets
// (the tile bins' buffer of a joined preparation; ~0: none).
struct ScanPush {
    uint32_t count = 0;
    uint32_t pass = 0;
    uint32_t capacity = ~0u;
};

// HOLO_VULKAN_HOST_POINTS=1: the points the projection left on the device are not read there
// (the occlusion rays and the splat's preparation take the host's, packed and uploaded), the
// hand-off before, for comparisons.
bool VulkanHostPointsForced();
// HOLO_VULKAN_HOST_SURFACES=1: the raycast scatterer's primary hits come back to the host and
// become points there (StoreHit), to go up again for the shading (DeviceRays::PrimaryPoints
// declines), for comparisons.
bool VulkanHostSurfacesForced();
// Whether the environment variable `name` is set to something other than "" or "0".
bool VulkanSwitchOn(const char* name);

// Recording helpers for the backends' command buffers: a memory barrier from the shader and
// transfer writes of `from`'s stages to the shader and transfer accesses of `to`'s, and one
// compute dispatch of `kernel` on `set` with `pushBytes` of push constants (none when 0).
void RecordBarrier(VkCommandBuffer commands, VkPipelineStageFlags from, VkPipelineStageFlags to);
void RecordDispatch(VkCommandBuffer commands, const ComputeKernel& kernel, VkDescriptorSet set,
                    const void* push, uint32_t pushBytes, uint32_t x, uint32_t y);

// The ray-tracing entry points (extension functions, from vkGetDeviceProcAddr).
struct RayTracingFunctions {
    PFN_vkCreateAccelerationStructureKHR createAccelerationStructure = nullptr;
    PFN_vkDestroyAccelerationStructureKHR destroyAccelerationStructure = nullptr;
    PFN_vkGetAccelerationStructureBuildSizesKHR getBuildSizes = nullptr;
    PFN_vkGetAccelerationStructureDeviceAddressKHR getAccelerationStructureAddress = nullptr;
    PFN_vkCmdBuildAccelerationStructuresKHR cmdBuild = nullptr;
    PFN_vkCreateRayTracingPipelinesKHR createRayTracingPipelines = nullptr;
    PFN_vkGetRayTracingShaderGroupHandlesKHR getShaderGroupHandles = nullptr;
    PFN_vkCmdTraceRaysKHR cmdTraceRays = nullptr;
};

struct VulkanSharedState;  // vulkan_context.cpp: the shared context and the settings it is made with

class VulkanContext {
  public:
    // The shared context; throws InputError naming render.backend when no usable device exists
    // (no loader or ICD, no compute queue, no shaderFloat64). The reason is kept: later calls
    // throw the same message without retrying.
    static VulkanContext& Shared();
    ~VulkanContext();
    VulkanContext(const VulkanContext&) = delete;
    VulkanContext& operator=(const VulkanContext&) = delete;

    VkInstance Instance() const { return instance_; }
    VkPhysicalDevice PhysicalDevice() const { return physical_; }
    VkDevice Device() const { return device_; }
    VkQueue Queue() const { return queue_; }
    uint32_t QueueFamily() const { return queueFamily_; }
    VkCommandPool CommandPool() const { return commandPool_; }
    const std::string& DeviceName() const { return deviceName_; }
    // Every device the loader listed, and the index of this one (render.device).
    const std::vector<GpuDeviceInfo>& Devices() const { return devices_; }
    std::size_t DeviceIndex() const { return deviceIndex_; }
    float TimestampPeriodNs() const { return timestampPeriod_; }
    bool HasTimestamps() const { return timestampBits_ > 0; }
    // Disk caches (docs/gpu.md "Caches on disk"): the pipeline cache every pipeline is made
    // with, loaded from the VulkanCacheFolder of the first run's propagate.cache_dir
    // (SetVulkanCacheRoot: when the context is made, or when that run's options come, if the
    // context was made before) and saved by SavePipelineCache (after a frame backend's first
    // frame, and when the context goes) to the same folder; the byte budget of every cache file
    // (VulkanCacheBudget); the device's identity for cache keys (DeviceCacheTag).
    VkPipelineCache PipelineCache() const { return pipelineCache_; }
    std::size_t DiskCacheBudget() const { return cacheBudgetBytes_; }
    const std::string& DeviceTag() const { return deviceTag_; }
    // The bytes handed to the pipeline cache from disk (0: none, or no run's options yet).
    std::size_t PipelineCacheLoadedBytes() const;
    // Writes the pipeline cache's data to its file when it grew since the load or the last
    // save; a failed write leaves the earlier file. Thread-safe.
    void SavePipelineCache();

    // Guards the queue and the command pool: several frame backends may exist at once.
    std::mutex& QueueMutex() { return queueMutex_; }

    // A buffer whose usage includes VK_BUFFER_USAGE_SHADER_DEVICE_ADDRESS_BIT gets memory
    // allocated with the device-address flag (needs HasRayTracing()).
    VulkanBuffer CreateBuffer(VkDeviceSize size, VkBufferUsageFlags usage, MemoryUse use);
    // The memory type for a resource that may use `allowed` types (an image's, say).
    uint32_t MemoryTypeFor(uint32_t allowed, MemoryUse use) const { return MemoryType(allowed, use); }
    void DestroyBuffer(VulkanBuffer& buffer);
    VkDeviceAddress BufferAddress(const VulkanBuffer& buffer) const;

    // Ray tracing (render.rays, docs/gpu.md "Rays"): VK_KHR_acceleration_structure,
    // VK_KHR_ray_tracing_pipeline and VK_KHR_deferred_host_operations with the
    // accelerationStructure, rayTracingPipeline, bufferDeviceAddress and shaderInt64 features,
    // enabled only where the device has them all. RayTracingProblem() says what is missing
    // ("" when nothing is).
    bool HasRayTracing() const { return rayTracingProblem_.empty(); }
    const std::string& RayTracingProblem() const { return rayTracingProblem_; }
    const RayTracingFunctions& Rt() const { return rt_; }
    VkDeviceSize ScratchAlignment() const { return scratchAlignment_; }
    // Ray queries (VK_KHR_ray_query with the rayQuery feature), enabled beside ray tracing where
    // the device has them: the occlusion rays' compute kernel (shaders/occlude.comp, binding 0
    // the top level, 1..3 as occlusion.rgen's), made on first use. RayQueryProblem() says
    // what is missing ("" when nothing is; HOLO_VULKAN_NO_RAY_QUERY=1 switches them off).
    bool HasRayQuery() const { return rayQueryProblem_.empty(); }
    const std::string& RayQueryProblem() const { return rayQueryProblem_; }
    const ComputeKernel& OccludeKernel();
    // The occlusion rays' pipeline (shaders/occlusion.rgen, .rmiss), made on first use;
    // requires HasRayTracing().
    const RayKernel& OcclusionKernel();
    // The shading's shadow rays (shaders/shade.rgen, occlusion.rmiss), likewise.
    const RayKernel& ShadeKernel();
    // Closest hits of host rays (shaders/intersect.rgen, .rmiss, .rchit), likewise.
    const RayKernel& IntersectKernel();
    // The scatterers' primary rays made on the device (shaders/primary.rgen, intersect.rmiss,
    // .rchit), likewise.
    const RayKernel& PrimaryKernel();

    // AssignAndProject after the device's shading (shaders/project.comp: binding 0 the
    // GpuProjectFrame, 1 and 2 the shading's points and radiances, 3 the projected points, 4
    // the occlusion rays' points, 5 the flags per workgroup), made on first use.
    const ComputeKernel& ProjectKernel();
    // The raycast scatterer's primary hits made into surface points (shaders/surface.comp:
    // binding 0 the GpuSurfaceFrame, 1 the primary samples, 2 and 3 the workgroups' hit counts
    // and their scan, 4 and 5 the shading's points and the host's copy, 6 the GpuSurfaceExtra,
    // 7..10 the mesh: vertex floats, triangle words, materials, texels; a 4-byte push
    // constant, the pass), made on first use.
    const ComputeKernel& SurfaceKernel();
    // viewports:K's draw of its points from its views (shaders/viewdraw.comp: binding 0 the
    // GpuViewDrawFrame, 1 and 2 the views' points and radiances, 3 the CDF, 4 the blocks'
    // starts, 5 and 6 the drawn points and radiances; a 4-byte push constant, the pass), made on
    // first use.
    const ComputeKernel& ViewDrawKernel();

    // A command slot with `timestamps` queries; freed by DestroyCommandSlot.
    CommandSlot CreateCommandSlot(uint32_t timestamps);
    void DestroyCommandSlot(CommandSlot& slot);
    // Resets the slot's command buffer and begins recording (one-time submit), resetting its
    // queries when it has them.
    void BeginCommands(CommandSlot& slot);
    // Ends, submits (under the queue mutex) and, with `wait`, waits for the slot's command
    // buffer (else WaitCommands does, before the slot is used again).
    void SubmitCommands(CommandSlot& slot, bool wait = true);
    // Waits for the slot's submission and resets its fence.
    void WaitCommands(CommandSlot& slot);
    // The milliseconds between timestamps `from` and `to` of the slot's last submission.
    double TimestampMs(const CommandSlot& slot, uint32_t from, uint32_t to) const;

    // The mesh splat (render.splat = "mesh", vulkan_mesh_splat.h): why the device cannot run
    // it (no VK_EXT_mesh_shader, a missing feature), empty where it can; the extension's draw
    // command, loaded where it can.
    const std::string& MeshShaderProblem() const { return meshProblem_; }
    PFN_vkCmdDrawMeshTasksEXT DrawMeshTasks() const { return drawMeshTasks_; }
    PFN_vkCmdDrawMeshTasksIndirectEXT DrawMeshTasksIndirect() const { return drawMeshTasksIndirect_; }

    const ComputeKernel& SplatKernel() const { return splat_; }
    const ComputeKernel& MultiplyKernel() const { return multiply_; }
    const ComputeKernel& EncodeKernel() const { return encode_; }
    const ComputeKernel& SpectrumSumKernel() const { return spectrumSum_; }
    const ComputeKernel& EmbedKernel() const { return embed_; }
    const ComputeKernel& AccumulateKernel() const { return accumulate_; }
    // The splat's preparation on the device (docs/gpu.md "Preparation on the device"):
    // prepare.comp (binding 0 the GpuPrepareFrame, 1 the points, 2 the masks, 3 the disks, 4
    // the bin counts, 5 the cursors, 6 the bins' point indices, 7 the workgroups' energies, 8-10
    // the mesh path's draw-list counts, offsets and lists, 11-12 its draws' ranges and indirect
    // commands; push: the pass), made where the device has 64-bit integers (HasInt64);
    // scan.comp (counts, offsets, cursors, block sums; push: ScanPush) and sort.comp (offsets,
    // the bins' indices; push: tiles per plane).
    bool HasInt64() const { return hasInt64_; }
    // The device's frame points: replaced by their owner (the rays; an empty value before it
    // frees or overwrites the buffers), read by the splat's preparation, which holds them in
    // use for the duration of `use(points)`.
    void PublishFramePoints(const DeviceFramePoints& points) {
        std::lock_guard<std::mutex> guard(framePointsMutex_);
        framePoints_ = points;
    }
    template <class Use>
    void WithFramePoints(Use&& use) {
        std::lock_guard<std::mutex> guard(framePointsMutex_);
        use(static_cast<const DeviceFramePoints&>(framePoints_));
    }
    // A submission that reads the published points after `use` returned (the frame's joined
    // preparation: docs/gpu.md "Preparation on the device"): its fence, from its submission
    // until its owner has waited for it (ReleaseFramePointsReader, before the fence is reset).
    // The rays overwrite those buffers only in later submissions, which BeginCommands orders
    // after it on the queue; before they free them they wait for it (WaitForFramePointsReader).
    void HoldFramePointsReader(VkFence fence) {
        std::lock_guard<std::mutex> guard(framePointsMutex_);
        framePointsReader_ = fence;
    }
    void ReleaseFramePointsReader(VkFence fence) {
        std::lock_guard<std::mutex> guard(framePointsMutex_);
        if (framePointsReader_ == fence) framePointsReader_ = VK_NULL_HANDLE;
    }
    void WaitForFramePointsReader();
    // The most bytes one storage-buffer binding spans (VkPhysicalDeviceLimits), or less by
    // HOLO_VULKAN_MAX_BUFFER_BYTES (to rehearse a smaller device).
    VkDeviceSize MaxStorageBufferRange() const { return maxStorageBufferRange_; }
    // A device that runs on the host's own cores (lavapipe).
    bool IsCpuDevice() const { return cpuDevice_; }
    const ComputeKernel& PrepareKernel() const { return prepare_; }
    const ComputeKernel& ScanKernel() const { return scan_; }
    const ComputeKernel& SortKernel() const { return sort_; }

    // Records and submits `record` on a one-off command buffer and waits (set-up copies).
    template <class Record>
    void SubmitAndWait(Record&& record);

  private:
    friend void SetVulkanCacheRoot(const std::string& cacheDir);
    friend void SetVulkanDevice(const std::string& choice);
    // Shared()'s work, with the shared state locked.
    static VulkanContext& SharedLocked(VulkanSharedState& state);
    // `cacheFolder`: the pipeline cache's folder ("" for none), or nullopt before any run's
    // options reached the Vulkan side (SetVulkanCacheRoot); the device ChooseGpuDevice picks
    // for `deviceChoice` (render.device) and `localRank`.
    VulkanContext(const std::optional<std::string>& cacheFolder, const std::string& deviceChoice, int localRank);
    void Release();
    void CreatePipelineCache(const std::optional<std::string>& cacheFolder);
    void LoadPipelineCache(const std::string& cacheFolder);
    // Binding 0 an acceleration structure when `sceneBinding`, the rest storage buffers; no
    // push constants when pushBytes is 0.
    ComputeKernel MakeKernel(const uint32_t* code, std::size_t bytes, int bindings, uint32_t pushBytes,
                             bool sceneBinding = false);
    void DestroyKernel(ComputeKernel& kernel);
    RayKernel MakeRayKernel(const uint32_t* raygen, std::size_t raygenBytes, const uint32_t* miss,
                            std::size_t missBytes, int bindings, const uint32_t* closestHit = nullptr,
                            std::size_t closestHitBytes = 0);
    void DestroyRayKernel(RayKernel& kernel);
    uint32_t MemoryType(uint32_t allowed, MemoryUse use) const;
    std::vector<uint32_t> MemoryTypes(uint32_t allowed, MemoryUse use, VkDeviceSize bytes) const;
    VkCommandBuffer BeginOneOff();
    void EndOneOff(VkCommandBuffer commands);

    VkInstance instance_ = VK_NULL_HANDLE;
    VkPhysicalDevice physical_ = VK_NULL_HANDLE;
    VkDevice device_ = VK_NULL_HANDLE;
    VkQueue queue_ = VK_NULL_HANDLE;
    uint32_t queueFamily_ = 0;
    VkCommandPool commandPool_ = VK_NULL_HANDLE;
    VkPhysicalDeviceMemoryProperties memory_{};
    std::string deviceName_;
    std::vector<GpuDeviceInfo> devices_;
    std::size_t deviceIndex_ = 0;
    std::string deviceTag_;
    uint32_t vendorId_ = 0, deviceId_ = 0;
    uint8_t pipelineCacheUuid_[VK_UUID_SIZE] = {};
    VkPipelineCache pipelineCache_ = VK_NULL_HANDLE;
    mutable std::mutex pipelineCacheMutex_;  // the path and the byte counts below
    std::string pipelineCachePath_;          // "": not saved
    std::size_t cacheBudgetBytes_ = 0;
    std::size_t pipelineCacheLoadedBytes_ = 0, pipelineCacheSavedBytes_ = 0;
    float timestampPeriod_ = 1.0f;
    uint32_t timestampBits_ = 0;
    std::mutex queueMutex_;
    std::string meshProblem_;
    PFN_vkCmdDrawMeshTasksEXT drawMeshTasks_ = nullptr;
    PFN_vkCmdDrawMeshTasksIndirectEXT drawMeshTasksIndirect_ = nullptr;
    ComputeKernel splat_, multiply_, encode_, spectrumSum_, embed_, accumulate_, prepare_, scan_, sort_;
    bool hasInt64_ = false, cpuDevice_ = false;
    VkDeviceSize maxStorageBufferRange_ = 0;
    std::mutex framePointsMutex_;
    DeviceFramePoints framePoints_;
    VkFence framePointsReader_ = VK_NULL_HANDLE;
    std::string rayTracingProblem_ = "not asked";
    RayTracingFunctions rt_;
    VkPhysicalDeviceRayTracingPipelinePropertiesKHR rayProperties_{};
    VkDeviceSize scratchAlignment_ = 256;
    std::mutex rayKernelMutex_;
    RayKernel occlusion_, shade_, intersect_, primary_;
    std::string rayQueryProblem_ = "not asked";
    ComputeKernel occlude_, project_, surface_, viewDraw_;
};

template <class Record>
void VulkanContext::SubmitAndWait(Record&& record) {
    std::lock_guard<std::mutex> guard(queueMutex_);
    VkCommandBuffer commands = BeginOneOff();
    record(commands);
    EndOneOff(commands);
}

// Throws std::runtime_error naming `what` when a Vulkan call fails (a broken invariant or a
// lost device, not bad input).
void CheckVulkan(VkResult result, const char* what);

}  // namespace holo
