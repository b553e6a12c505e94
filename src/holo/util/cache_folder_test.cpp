// TrimCacheFolder and MarkCacheFileUsed on small files with set modification times: which
// files a budget leaves, and that it never removes the kept file or another kind of file.
#include "holo/util/cache_folder.h"

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <set>
#include <string>

#include "holo/io/test_support.h"

namespace holo {
namespace {

namespace fs = std::filesystem;

// A file of `bytes` bytes last written `minutesAgo` minutes ago.
void MakeFile(const testing::ScopedTempDir& dir, const std::string& name, std::size_t bytes, int minutesAgo) {
    testing::WriteText(dir.File(name), std::string(bytes, 'x'));
    fs::last_write_time(dir.File(name), fs::file_time_type::clock::now() - std::chrono::minutes(minutesAgo));
}

std::set<std::string> Names(const testing::ScopedTempDir& dir) {
    const std::vector<std::string> entries = dir.Entries();
    return {entries.begin(), entries.end()};
}

// Four 100-byte .hvc files, oldest first a, b, c, d (d just written), and files of other
// kinds older than all of them: a text file, a half-written file's temporary name and a
// folder named like a cache file.
void MakeFolder(const testing::ScopedTempDir& dir) {
    MakeFile(dir, "a.hvc", 100, 40);
    MakeFile(dir, "b.hvc", 100, 30);
    MakeFile(dir, "c.hvc", 100, 20);
    MakeFile(dir, "d.hvc", 100, 0);
    MakeFile(dir, "notes.txt", 1000, 50);
    MakeFile(dir, ".e.hvc.tmp-1-2-0000abcd", 1000, 50);
    fs::create_directory(dir.Path() / "f.hvc");
}

const std::set<std::string> kOthers = {"notes.txt", ".e.hvc.tmp-1-2-0000abcd", "f.hvc"};

std::set<std::string> OthersAnd(std::set<std::string> names) {
    names.insert(kOthers.begin(), kOthers.end());
    return names;
}

TEST(CacheFolder, RemovesTheLeastRecentlyUsedBeyondTheBudget) {
    const testing::ScopedTempDir dir;
    MakeFolder(dir);
    TrimCacheFolder(dir.Path(), ".hvc", 400, dir.Path() / "d.hvc");  // all fit
    EXPECT_EQ(Names(dir), OthersAnd({"a.hvc", "b.hvc", "c.hvc", "d.hvc"}));
    TrimCacheFolder(dir.Path(), ".hvc", 250, dir.Path() / "d.hvc");  // 400 bytes: a and b go
    EXPECT_EQ(Names(dir), OthersAnd({"c.hvc", "d.hvc"}));
}

TEST(CacheFolder, BudgetZeroKeepsOnlyTheFileJustWritten) {
    const testing::ScopedTempDir dir;
    MakeFolder(dir);
    TrimCacheFolder(dir.Path(), ".hvc", 0, dir.Path() / "d.hvc");
    EXPECT_EQ(Names(dir), OthersAnd({"d.hvc"}));
}

// The kept file is never removed, even when it is the oldest (another process's clock, or a
// rename that kept an old time): the next oldest go instead.
TEST(CacheFolder, TheKeptFileStaysWhateverItsAge) {
    const testing::ScopedTempDir dir;
    MakeFolder(dir);
    TrimCacheFolder(dir.Path(), ".hvc", 150, dir.Path() / "a.hvc");
    EXPECT_EQ(Names(dir), OthersAnd({"a.hvc"}));
}

// A use refreshes a file's time: the old file that was just read outlives newer ones.
TEST(CacheFolder, AUseMakesAFileRecent) {
    const testing::ScopedTempDir dir;
    MakeFolder(dir);
    MarkCacheFileUsed(dir.Path() / "a.hvc");
    TrimCacheFolder(dir.Path(), ".hvc", 200, dir.Path() / "d.hvc");
    EXPECT_EQ(Names(dir), OthersAnd({"a.hvc", "d.hvc"}));
}

// Files of the same time go in the order of their names, whatever the directory's order.
TEST(CacheFolder, EqualTimesGoByName) {
    const testing::ScopedTempDir dir;
    for (const char* name : {"y.hvc", "x.hvc", "z.hvc"}) MakeFile(dir, name, 100, 10);
    fs::last_write_time(dir.File("x.hvc"), fs::last_write_time(dir.File("y.hvc")));
    fs::last_write_time(dir.File("z.hvc"), fs::last_write_time(dir.File("y.hvc")));
    MakeFile(dir, "new.hvc", 100, 0);
    TrimCacheFolder(dir.Path(), ".hvc", 250, dir.Path() / "new.hvc");
    EXPECT_EQ(Names(dir), (std::set<std::string>{"z.hvc", "new.hvc"}));
}

// A folder that is not there (another process removed the cache) and a file that is not:
// nothing happens, nothing throws.
TEST(CacheFolder, MissingFolderOrFileIsNoError) {
    const testing::ScopedTempDir dir;
    EXPECT_NO_THROW(TrimCacheFolder(dir.Path() / "gone", ".hvc", 0, dir.Path() / "gone" / "a.hvc"));
    EXPECT_NO_THROW(MarkCacheFileUsed(dir.Path() / "gone.hvc"));
    EXPECT_TRUE(Names(dir).empty());
}

}  // namespace
}  // namespace holo
