#include "holo/util/stats.h"

#include <fmt/format.h>

namespace holo {

void Stats::Merge(const Stats& other) {
    for (auto& [k, v] : other.milliseconds) milliseconds[k] += v;
    for (auto& [k, v] : other.counters) counters[k] += v;
    for (auto& [k, v] : other.labels) labels[k] = v;
}

std::string Stats::Table() const {
    std::string out = "stage                 milliseconds\n";
    for (auto& [k, v] : milliseconds) out += fmt::format("  {:<20}{:>12.3f}\n", k, v);
    if (!counters.empty()) {
        out += "counter                      count\n";
        for (auto& [k, v] : counters) out += fmt::format("  {:<20}{:>12}\n", k, v);
    }
    for (auto& [k, v] : labels) out += fmt::format("  {:<20}{}\n", k, v);
    return out;
}

}  // namespace holo
