// The paper's disk path on Vulkan (render.splat = "mesh", docs/gpu.md "The mesh path"): each
// prepared disk (GpuDisk, the same array the compute splat reads) is drawn by a mesh shader as
// 16 triangles, one per angular segment, those of invisible segments culled; a fragment shader
// evaluates each pixel with the compute splat's own functions (shaders/splat_row.glsl) and the
// blend adds the values into one RG32F attachment layer per recording-plane slot (3 k + c),
// copied into the planes buffer afterwards. The fragments are exactly the compute splat's; only
// the order of the additions differs.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "holo/gpu/vulkan_context.h"

namespace holo {

// Throws InputError naming render.splat where `context`'s device cannot run the mesh path.
void RequireMeshSplat(const VulkanContext& context);

// The disks one mesh draw takes at most: HOLO_FAN_CHUNK (65535 workgroups), or
// HOLO_VULKAN_MESH_DRAW_DISKS=N (N from 1 up: for tests, many draws a slot at small sizes;
// another value: one line naming the variable).
uint32_t MeshDrawDisks();

class MeshSplat {
  public:
    // For `slots` planes of width x height pixels (fragment counters per 16 x 16 tile, as the
    // compute splat's). Throws InputError naming render.splat where the device cannot run it.
    MeshSplat(VulkanContext& context, int width, int height, std::size_t slots);
    ~MeshSplat();
    MeshSplat(const MeshSplat&) = delete;
    MeshSplat& operator=(const MeshSplat&) = delete;

    // Records the splat of disks[i] for each i with slot[i] < slots (the others are not drawn)
    // into `planes` (slot s at s * width * height complex values), and each tile's fragment
    // count into `fragments`; `fastTrig`: hologram.trig = "fast". No frame may be in flight
    // (the draw list and the descriptor set are rewritten).
    void Record(VkCommandBuffer commands, const VulkanBuffer& disks, const std::vector<uint32_t>& slot,
                bool fastTrig, const VulkanBuffer& fragments, const VulkanBuffer& planes);
    // The same from draw lists already on the device (the splat's preparation there writes
    // them, prepare.comp pass 1), slot s's disks in point order, drawn by `chunks` indirect
    // draws a slot whose ranges in drawList and commands (VkDrawMeshTasksIndirectCommandEXT)
    // prepare.comp pass 3 wrote: draw s chunks + j at ranges[s chunks + j] (first, count).
    void RecordIndirect(VkCommandBuffer commands, const VulkanBuffer& disks, const VulkanBuffer& drawList,
                        const VulkanBuffer& ranges, const VulkanBuffer& indirect, uint32_t chunks, bool fastTrig,
                        const VulkanBuffer& fragments, const VulkanBuffer& planes);

  private:
    void Release();
    // The fans of draws_[s] .. draws_[s + 1] for each slot s, each draw's range at ranges[draw];
    // their workgroups from `indirect`, or drawGroups_ where it is null.
    void RecordFans(VkCommandBuffer commands, const VulkanBuffer& disks, const VulkanBuffer& drawList,
                    const VulkanBuffer& ranges, const VulkanBuffer* indirect, bool fastTrig,
                    const VulkanBuffer& fragments, const VulkanBuffer& planes);

    VulkanContext& context_;
    int width_, height_, tilesX_, tileCount_;
    std::size_t slots_;
    VkImage image_ = VK_NULL_HANDLE;
    VkDeviceMemory imageMemory_ = VK_NULL_HANDLE;
    std::vector<VkImageView> views_;  // one per slot
    VkDescriptorSetLayout setLayout_ = VK_NULL_HANDLE;
    VkPipelineLayout layout_ = VK_NULL_HANDLE;
    VkPipeline pipeline_ = VK_NULL_HANDLE;
    VkDescriptorPool pool_ = VK_NULL_HANDLE;
    VkDescriptorSet set_ = VK_NULL_HANDLE;
    VulkanBuffer drawList_, hostRanges_;  // Record's draw list and draws' ranges (the host's)
    std::vector<uint32_t> draws_;          // slot s's draws: [draws_[s], draws_[s + 1])
    std::vector<uint32_t> drawGroups_;     // Record's: each draw's workgroups
};

}  // namespace holo
