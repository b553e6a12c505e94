// Which Vulkan device a run uses (render.device, docs/gpu.md "Choosing the device"): the
// choice as a plain function over the devices the loader lists, so that it is the same in the
// backend, in `holo info --devices` and in the tests (which have one device and fake the rest).
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <vector>

namespace holo {

// One device as the loader lists it.
struct GpuDeviceInfo {
    std::string name;
    // 0 discrete GPU, 1 integrated, 2 virtual, 3 a CPU (lavapipe: correct, slow), 4 other.
    int rank = 4;
    std::string unusable;  // why holo cannot run on it ("" when it can)
    std::string capabilities;  // what of the backend runs there: ListVulkanDevices only (holo info)
};

// The kind a rank names: "discrete GPU", "integrated GPU", "virtual GPU", "CPU", "other".
const char* GpuDeviceKind(int rank);

// The index in `devices` of the device that `choice` (render.device) names:
//  - "auto": among the usable devices of the best rank, the localRank-th modulo their count
//    (localRank is 0 outside an MPI launcher: LauncherLocalRank), so that the ranks of one node
//    spread over its GPUs; nullopt when no device is usable (the caller says why);
//  - digits: that index, which must be usable;
//  - anything else: the first usable device whose name contains it, in any case.
// An explicit choice that names no usable device throws InputError naming render.device, the
// value and every device with its index.
std::optional<std::size_t> ChooseGpuDevice(const std::vector<GpuDeviceInfo>& devices, const std::string& choice,
                                           int localRank);

// The node-local rank an MPI launcher gives the process (OMPI_COMM_WORLD_LOCAL_RANK, then
// MPI_LOCALRANKID, then SLURM_LOCALID), 0 without one; a value that is not a non-negative
// integer is an InputError naming the variable.
int LauncherLocalRank();

// The devices one per line, "  [i] name (kind)" and why where unusable, `chosen` marked; each
// usable device's capabilities on an indented line below it.
std::string DescribeGpuDevices(const std::vector<GpuDeviceInfo>& devices, std::optional<std::size_t> chosen);

}  // namespace holo
