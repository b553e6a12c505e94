// Helpers for the GPU's tests (header only; include from gpu/*_test.cpp).
#pragma once

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "holo/core/options.h"
#include "holo/project/pipeline.h"
#include "holo/splat/occlusion.h"
#include "holo/util/config.h"
#include "holo/util/error.h"

// Under AddressSanitizer (scripts/sanitize.sh) the driver's own allocations (lavapipe, LLVM,
// glslang inside VkFFT) are reported as leaks that cannot be suppressed by name, and its JIT
// runs many times slower: every test that would make the Vulkan device, in this process or a
// child, says so first and is skipped; the Release pass of scripts/test.sh runs them.
#if defined(__SANITIZE_ADDRESS__)
#define HOLO_SKIP_UNDER_ASAN() \
    GTEST_SKIP() << "Vulkan tests run in the Release build (scripts/test.sh), not under AddressSanitizer"
#else
#define HOLO_SKIP_UNDER_ASAN() \
    do {                       \
    } while (0)
#endif

namespace holo::testing {

// Run options for a 160 x 90 SLM with `sets` (table.key=value) on top; every key read.
inline RunOptions SmallRunOptions(const std::vector<std::string>& sets) {
    Config config;
    config.Set("slm.width=160");
    config.Set("slm.height=90");
    for (const std::string& s : sets) config.Set(s);
    RunOptions options = ParseRunOptions(config);
    config.CheckAllRead();
    return options;
}

// The occlusion rays' settings of `pipeline`'s frame `frame`, as the point source makes them.
inline OcclusionSettings OcclusionSettingsFor(const RunOptions& o, const PointPipeline& pipeline, uint64_t frame) {
    HOLO_CHECK(o.render.seed == pipeline.Options().render.seed);
    return pipeline.FrameOcclusion(frame);
}

}  // namespace holo::testing
