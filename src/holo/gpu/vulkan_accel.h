// The scene's acceleration structures on the Vulkan device (docs/gpu.md "Rays"): a bottom
// level over the scene's triangles (holo's Scene is flattened at loading: every instance's
// triangles in world space, one mesh, as Embree's one geometry) and a top level holding it
// once with the identity transform. Built on the device (lavapipe has no host builds) once
// per scene; Update() refits the bottom level in place when the same triangles moved and
// rebuilds when they changed; a camera that moves changes nothing here.
#pragma once

#include <vulkan/vulkan.h>

#include <cstddef>

#include "holo/gpu/vulkan_context.h"
#include "holo/scene/scene.h"

namespace holo {

class VulkanAccel {
  public:
    // Requires context.HasRayTracing(); the scene must pass Scene::Validate().
    VulkanAccel(VulkanContext& context, const Scene& scene);
    ~VulkanAccel();
    VulkanAccel(const VulkanAccel&) = delete;
    VulkanAccel& operator=(const VulkanAccel&) = delete;

    // The scene changed: refit when it has the same triangles (vertex and index counts,
    // indices), rebuild otherwise.
    void Update(const Scene& scene);

    VkAccelerationStructureKHR Top() const { return top_.handle; }
    std::size_t Triangles() const { return triangles_; }
    int Builds() const { return builds_; }  // full builds so far (refits not counted)
    int Refits() const { return refits_; }

  private:
    struct Level {
        VkAccelerationStructureKHR handle = VK_NULL_HANDLE;
        VulkanBuffer storage;
    };
    void Upload(const Scene& scene);
    void Build(bool refit);
    void Release();

    VulkanContext& context_;
    VulkanBuffer vertices_, indices_, instance_, scratch_;
    Level bottom_, top_;
    std::size_t vertexCount_ = 0, triangles_ = 0;
    std::vector<uint32_t> sceneIndices_;  // to tell a refit from a rebuild
    int builds_ = 0, refits_ = 0;
};

}  // namespace holo
