// The Vulkan backend's cache files without a device (docs/gpu.md "Caches on disk"): a write
// trims the folder to its budget, least recently used first, a read counts as a use, and
// HOLO_VULKAN_CACHE_BYTES sets the budget. Compiled where holo has the Vulkan backend.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "holo/io/test_support.h"

#if HOLO_HAVE_VULKAN
#include "holo/gpu/vulkan_disk_cache.h"

namespace holo {
namespace {

namespace fs = std::filesystem;

// Sets HOLO_VULKAN_CACHE_BYTES (unsets it for nullptr) and puts the old value back.
class BudgetVariable {
  public:
    explicit BudgetVariable(const char* value) {
        if (const char* old = std::getenv(kName)) old_ = old;
        value ? ::setenv(kName, value, 1) : ::unsetenv(kName);
    }
    ~BudgetVariable() { old_ ? ::setenv(kName, old_->c_str(), 1) : ::unsetenv(kName); }

  private:
    static constexpr const char* kName = "HOLO_VULKAN_CACHE_BYTES";
    std::optional<std::string> old_;
};

TEST(VulkanCacheBudget, DefaultAndVariable) {
    {
        const BudgetVariable unset(nullptr);
        EXPECT_EQ(VulkanCacheBudget(), std::size_t(256) << 20);
    }
    const std::vector<std::pair<const char*, std::size_t>> values = {
        {"", std::size_t(256) << 20}, {"0", 0}, {"1048576", 1048576}, {"18446744073709551615", SIZE_MAX}};
    for (const auto& [text, bytes] : values) {
        const BudgetVariable set(text);
        EXPECT_EQ(VulkanCacheBudget(), bytes) << '"' << text << '"';
    }
}

// Not a non-negative integer: one line naming the variable and the value (the CLI prints it
// and exits with status 2: VulkanCache.BadBudgetIsAnInputError).
TEST(VulkanCacheBudget, BadValueNamesTheVariable) {
    for (const char* text :
         {"-1", "+5", " 5", "5 ", "256MiB", "1e9", "0x10", "lots", "18446744073709551616"}) {
        const BudgetVariable set(text);
        testing::ExpectInputError([] { VulkanCacheBudget(); }, {"HOLO_VULKAN_CACHE_BYTES", text});
    }
}

// The names of the entries of `folder`.
std::set<std::string> Names(const std::string& folder) {
    std::set<std::string> names;
    for (const fs::directory_entry& entry : fs::directory_iterator(folder))
        names.insert(entry.path().filename().string());
    return names;
}

std::string Name(const std::string& path) { return fs::path(path).filename().string(); }

// Three plans' files, of 1 KiB payloads, written 30, 20 and 10 minutes ago, and a text file
// older than all; the oldest is read (a use), the second read with another key (no use). A
// fourth file with a budget of two and a half files: the second and third go. A fifth with a
// budget of 0: only it is left of the .hvc files.
TEST(VulkanCacheFiles, WriteTrimsTheLeastRecentlyUsed) {
    const testing::ScopedTempDir dir;
    const std::string folder = (dir.Path() / "vulkan").string();
    const std::vector<uint8_t> payload(1024, 7);
    std::vector<std::string> paths;
    for (int i = 0; i < 5; ++i)
        paths.push_back(VulkanCachePath(folder, "vkfft", "plan " + std::to_string(i)));
    for (int i = 0; i < 3; ++i) {
        ASSERT_TRUE(WriteVulkanCacheFile(paths[i], "plan " + std::to_string(i), payload.data(),
                                         payload.size(), SIZE_MAX));
        fs::last_write_time(paths[i], fs::file_time_type::clock::now() - std::chrono::minutes(30 - 10 * i));
    }
    testing::WriteText(folder + "/keep.txt", "not a cache file");
    fs::last_write_time(folder + "/keep.txt", fs::file_time_type::clock::now() - std::chrono::hours(1));
    std::vector<uint8_t> read;
    ASSERT_TRUE(ReadVulkanCacheFile(paths[0], "plan 0", read));
    EXPECT_EQ(read, payload);
    EXPECT_FALSE(ReadVulkanCacheFile(paths[1], "plan 9", read));
    const std::size_t fileBytes = fs::file_size(paths[0]);
    ASSERT_TRUE(WriteVulkanCacheFile(paths[3], "plan 3", payload.data(), payload.size(), fileBytes * 5 / 2));
    EXPECT_EQ(Names(folder), (std::set<std::string>{Name(paths[0]), Name(paths[3]), "keep.txt"}));
    ASSERT_TRUE(WriteVulkanCacheFile(paths[4], "plan 4", payload.data(), payload.size(), 0));
    EXPECT_EQ(Names(folder), (std::set<std::string>{Name(paths[4]), "keep.txt"}));
    ASSERT_TRUE(ReadVulkanCacheFile(paths[4], "plan 4", read));
    EXPECT_EQ(read, payload);
}

}  // namespace
}  // namespace holo
#endif
