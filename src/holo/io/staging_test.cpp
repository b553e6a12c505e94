// Issue 16: no file left behind. Failed runs remove the folders they created, signals remove
// registered partial files, a dead process's staging folder is removed by the next run, and
// messages name the user's path rather than the staging path.
#include <fmt/format.h>
#include <gtest/gtest.h>
#include <unistd.h>

#include <sys/stat.h>

#include <cstdio>
#include <filesystem>
#include <thread>

#include "holo/io/cleanup.h"
#include "holo/io/file.h"
#include "holo/io/output_dir.h"
#include "holo/io/png.h"
#include "holo/io/test_support.h"
#include "holo/util/error.h"

namespace holo {
namespace {

namespace fs = std::filesystem;
using testing::ExpectInputError;
using testing::ScopedTempDir;

TEST(Staging, MessagesNameTheUsersPathNotTheStagingPath) {
    EXPECT_EQ(UserPath("out/.holo-partial-123/phase_r_000.png"), "out/phase_r_000.png");
    EXPECT_EQ(UserPath("out/.holo-partial-123/.phase_r_000.png.tmp-1-2-abc"), "out/phase_r_000.png");
    EXPECT_EQ(UserPath("out/phase_r_000.png"), "out/phase_r_000.png");
    ScopedTempDir dir;
    StagedDirectory out(dir.File("run"));
    std::string staged = out.File("a.png");
    fs::create_directory(staged);  // the write cannot replace a folder
    std::string message = ExpectInputError([&] { WritePng(staged, Image(1, 1, 1, 8)); }, {"run/a.png"});
    EXPECT_EQ(message.find(".holo-partial"), std::string::npos) << message;
}

TEST(Staging, FailedRunRemovesTheFoldersItCreated) {
    ScopedTempDir dir;
    {
        StagedDirectory out(dir.File("new/sub"));
        WriteFileAtomically(out.File("a.txt"), [](AtomicFile& f) { f.Write("x"); });
        EXPECT_TRUE(fs::is_directory(dir.File("new/sub")));
    }  // not committed: as if the run failed
    EXPECT_FALSE(fs::exists(dir.File("new")));
    fs::create_directory(dir.File("kept"));
    { StagedDirectory out(dir.File("kept")); }
    EXPECT_TRUE(fs::is_directory(dir.File("kept")));  // existed before: stays, empty
    EXPECT_TRUE(fs::is_empty(dir.File("kept")));
    {
        StagedDirectory out(dir.File("done"));
        WriteFileAtomically(out.File("a.txt"), [](AtomicFile& f) { f.Write("x"); });
        out.Commit();
    }
    EXPECT_TRUE(fs::exists(dir.File("done/a.txt")));
    ExpectInputError([&] { StagedDirectory missing(dir.File("absent"), false); }, {"absent"});
}

TEST(Staging, StaleStagingOfADeadProcessIsRemovedByTheNextRun) {
    ScopedTempDir dir;
    fs::create_directories(dir.File("run/.holo-partial-999999999"));  // beyond Linux's pid_max
    testing::WriteText(dir.File("run/.holo-partial-999999999/phase_r_000.png"), "partial");
    std::string live = fmt::format("run/.holo-partial-{}", ::getppid());  // a running process
    fs::create_directories(dir.File(live));
    { StagedDirectory out(dir.File("run")); }
    EXPECT_FALSE(fs::exists(dir.File("run/.holo-partial-999999999")));
    EXPECT_TRUE(fs::exists(dir.File(live)));
}

TEST(Staging, SignalCleanupRemovesRegisteredPartials) {
    ScopedTempDir dir;
    fs::create_directories(dir.File("made/.holo-partial-1"));
    testing::WriteText(dir.File("made/.holo-partial-1/a.png"), "x");
    // More files than the registry has slots: the staging folder is emptied as a whole.
    for (int k = 0; k < 1000; ++k)
        testing::WriteText(dir.File(fmt::format("made/.holo-partial-1/f{}.png", k)), "x");
    fs::create_directories(dir.File("made/.holo-partial-1/tables/deep"));  // eval stages subfolders
    testing::WriteText(dir.File("made/.holo-partial-1/tables/deep/t.md"), "x");
    testing::WriteText(dir.File("loose.tmp"), "x");
    fs::create_directories(dir.File("kept"));
    testing::WriteText(dir.File("kept/user.txt"), "x");
    RegisterPartial(dir.File("kept"), PartialKind::Created);
    RegisterPartial(dir.File("made"), PartialKind::Created);
    RegisterPartial(dir.File("made/.holo-partial-1"), PartialKind::Staging);
    RegisterPartial(dir.File("loose.tmp"), PartialKind::File);
    RemoveRegisteredPartials();
    EXPECT_FALSE(fs::exists(dir.File("made")));
    EXPECT_FALSE(fs::exists(dir.File("loose.tmp")));
    EXPECT_TRUE(fs::exists(dir.File("kept/user.txt")));  // a created folder is removed only when empty
    for (const char* p : {"kept", "made", "made/.holo-partial-1", "loose.tmp"})
        UnregisterPartial(dir.File(p));
}

TEST(BoundedReads, DevicesAreRefusedAndPipesCapped) {
    // /dev/zero was read towards the 16 GiB limit.
    ExpectInputError([] { ReadFileBytes("/dev/zero"); }, {"/dev/zero", "device"});
    ExpectInputError([] { ReadPng("/dev/urandom"); }, {"/dev/urandom"});
    ScopedTempDir dir;
    std::string fifo = dir.File("pipe");
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
    std::thread writer([&] {
        std::FILE* out = std::fopen(fifo.c_str(), "wb");
        std::fwrite("ply\n", 1, 4, out);
        std::fclose(out);
    });
    EXPECT_EQ(ReadFileBytes(fifo).size(), 4u);
    writer.join();
}

}  // namespace
}  // namespace holo
