#include "holo/gpu/device_choice.h"

#include <fmt/core.h>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cstdlib>

#include "holo/util/error.h"

namespace holo {

namespace {

std::string Lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return s;
}

// The value as a non-negative integer, when it is all digits (and fits).
std::optional<std::size_t> Digits(const std::string& s) {
    if (s.empty() || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
        return std::nullopt;
    std::size_t value = 0;
    const auto [end, error] = std::from_chars(s.data(), s.data() + s.size(), value);
    if (error != std::errc() || end != s.data() + s.size()) return std::nullopt;
    return value;
}

[[noreturn]] void NoSuchDevice(const std::vector<GpuDeviceInfo>& devices, const std::string& choice,
                               const std::string& why) {
    std::string list;
    for (std::size_t i = 0; i < devices.size(); ++i)
        list += fmt::format("{}[{}] {}{}", i ? ", " : "", i, devices[i].name,
                            devices[i].unusable.empty() ? "" : " (unusable)");
    ThrowInput("render.device = \"{}\": {}; the devices: {}", choice, why, list.empty() ? "none" : list);
}

}  // namespace

const char* GpuDeviceKind(int rank) {
    switch (rank) {
        case 0: return "discrete GPU";
        case 1: return "integrated GPU";
        case 2: return "virtual GPU";
        case 3: return "CPU";
        default: return "other";
    }
}

std::optional<std::size_t> ChooseGpuDevice(const std::vector<GpuDeviceInfo>& devices, const std::string& choice,
                                           int localRank) {
    if (choice == "auto") {
        int best = 99;
        for (const GpuDeviceInfo& d : devices)
            if (d.unusable.empty()) best = std::min(best, d.rank);
        std::vector<std::size_t> candidates;
        for (std::size_t i = 0; i < devices.size(); ++i)
            if (devices[i].unusable.empty() && devices[i].rank == best) candidates.push_back(i);
        if (candidates.empty()) return std::nullopt;
        return candidates[std::size_t(std::max(localRank, 0)) % candidates.size()];
    }
    if (const std::optional<std::size_t> index = Digits(choice)) {
        if (*index >= devices.size())
            NoSuchDevice(devices, choice, fmt::format("no device has index {}", *index));
        if (!devices[*index].unusable.empty())
            NoSuchDevice(devices, choice, fmt::format("{} cannot run holo: {}", devices[*index].name,
                                                      devices[*index].unusable));
        return *index;
    }
    const std::string wanted = Lower(choice);
    for (std::size_t i = 0; i < devices.size(); ++i)
        if (devices[i].unusable.empty() && Lower(devices[i].name).find(wanted) != std::string::npos) return i;
    NoSuchDevice(devices, choice, "no usable device's name contains it");
}

int LauncherLocalRank() {
    for (const char* variable : {"OMPI_COMM_WORLD_LOCAL_RANK", "MPI_LOCALRANKID", "SLURM_LOCALID"}) {
        const char* value = std::getenv(variable);
        if (!value) continue;
        const std::optional<std::size_t> rank = Digits(value);
        if (!rank || *rank > 1u << 20)
            ThrowInput("{} = \"{}\": expected the launcher's node-local rank, a non-negative integer", variable,
                       value);
        return int(*rank);
    }
    return 0;
}

std::string DescribeGpuDevices(const std::vector<GpuDeviceInfo>& devices, std::optional<std::size_t> chosen) {
    std::string out;
    for (std::size_t i = 0; i < devices.size(); ++i) {
        const GpuDeviceInfo& d = devices[i];
        out += fmt::format("{} [{}] {} ({})", chosen == i ? "*" : " ", i, d.name, GpuDeviceKind(d.rank));
        if (!d.unusable.empty()) out += fmt::format(": unusable, {}", d.unusable);
        out += "\n";
        if (!d.capabilities.empty()) out += fmt::format("      {}\n", d.capabilities);
    }
    return out;
}

}  // namespace holo
