// Atomic file replacement: complete new contents or the old file, never a partial file or a leftover.
#include "common/atomic_file.h"

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace rqf {
namespace {

using ::testing::HasSubstr;

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("rqf_atomic_file_test_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::vector<std::string> Entries() const {
    std::vector<std::string> names;
    for (const auto& entry : std::filesystem::directory_iterator(dir_))
      names.push_back(entry.path().filename());
    std::sort(names.begin(), names.end());
    return names;
  }

  std::filesystem::path dir_;
};

std::string ReadAll(const std::filesystem::path& path) {
  std::ifstream input(path, std::ios::binary);
  std::stringstream contents;
  contents << input.rdbuf();
  return contents.str();
}

TEST_F(AtomicFileTest, WritesTheWholeContentsAndLeavesNoTemporaryFile) {
  std::string contents(3 << 20, '\0');  // 3 MiB, bigger than one write() may take
  for (size_t i = 0; i < contents.size(); ++i) contents[i] = static_cast<char>(i * 131 % 251);
  ASSERT_TRUE(WriteFileAtomically(dir_ / "data.bin", contents).ok());
  EXPECT_EQ(ReadAll(dir_ / "data.bin"), contents);
  EXPECT_THAT(Entries(), ::testing::ElementsAre("data.bin"));
  EXPECT_EQ(std::filesystem::status(dir_ / "data.bin").permissions() & std::filesystem::perms::others_read,
            std::filesystem::perms::others_read);
}

TEST_F(AtomicFileTest, ReplacesAnExistingFileCompletely) {
  ASSERT_TRUE(WriteFileAtomically(dir_ / "f.csv", std::string(10000, 'a')).ok());
  ASSERT_TRUE(WriteFileAtomically(dir_ / "f.csv", "short").ok());
  EXPECT_EQ(ReadAll(dir_ / "f.csv"), "short");
  EXPECT_THAT(Entries(), ::testing::ElementsAre("f.csv"));
}

TEST_F(AtomicFileTest, StreamedPiecesArriveInOrderOnlyAtCommit) {
  ASSERT_TRUE(WriteFileAtomically(dir_ / "ckpt", "old").ok());
  auto writer = AtomicFileWriter::Open(dir_ / "ckpt");
  ASSERT_TRUE(writer.ok()) << writer.status().ToString();
  ASSERT_TRUE(writer->Append("new ").ok());
  ASSERT_TRUE(writer->Append("contents").ok());
  EXPECT_EQ(ReadAll(dir_ / "ckpt"), "old");  // not yet visible
  EXPECT_TRUE(std::filesystem::exists(writer->temp_path()));
  EXPECT_TRUE(IsAtomicTempFileName(writer->temp_path().filename().string()));
  ASSERT_TRUE(writer->Commit().ok());
  EXPECT_EQ(ReadAll(dir_ / "ckpt"), "new contents");
  EXPECT_THAT(Entries(), ::testing::ElementsAre("ckpt"));
  EXPECT_EQ(writer->Commit().code(), StatusCode::kInternal);  // finished writers refuse more work
  EXPECT_EQ(writer->Append("x").code(), StatusCode::kInternal);
}

TEST_F(AtomicFileTest, WriterDestroyedWithoutCommitLeavesTheOldFileAndNoTemporary) {
  ASSERT_TRUE(WriteFileAtomically(dir_ / "keep", "old").ok());
  {
    auto writer = AtomicFileWriter::Open(dir_ / "keep");
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer->Append("half-written").ok());
  }
  EXPECT_EQ(ReadAll(dir_ / "keep"), "old");
  EXPECT_THAT(Entries(), ::testing::ElementsAre("keep"));
}

TEST_F(AtomicFileTest, MovedWriterCommitsOnceAndTheMovedFromOneIsInert) {
  auto opened = AtomicFileWriter::Open(dir_ / "moved");
  ASSERT_TRUE(opened.ok());
  AtomicFileWriter writer = std::move(opened).value();
  ASSERT_TRUE(writer.Append("payload").ok());
  AtomicFileWriter other = std::move(writer);
  ASSERT_TRUE(other.Commit().ok());
  EXPECT_EQ(ReadAll(dir_ / "moved"), "payload");
  EXPECT_THAT(Entries(), ::testing::ElementsAre("moved"));
}

// The learner stops on a full disk instead of going on past failed writes (issue 30): it knows one by the errno's
// message in the writers' kIoError.
TEST(DiskFullTest, AWriteThatFoundNoSpaceIsADiskFullAndOtherFailuresAreNot) {
  EXPECT_TRUE(IsDiskFull(IoError(std::string("write to '/r/ckpt.tmp-x': ") + std::strerror(ENOSPC))));
  EXPECT_TRUE(IsDiskFull(IoError(std::string("cannot flush /r/train.csv: ") + std::strerror(EDQUOT))));
  EXPECT_FALSE(IsDiskFull(IoError(std::string("open '/r/x': ") + std::strerror(EACCES))));
  EXPECT_FALSE(IsDiskFull(InvalidArgumentError(std::strerror(ENOSPC)))) << "only a failed write";
  EXPECT_FALSE(IsDiskFull(Status::Ok()));
}

TEST(DiskFullTest, FreeBytesAreThoseOfTheFileSystemHoldingThePath) {
  EXPECT_GT(FreeBytes(std::filesystem::temp_directory_path()), 0);
  EXPECT_EQ(FreeBytes("/no/such/folder/rqf"), -1);
}

TEST_F(AtomicFileTest, MissingFolderIsAnIoErrorNamingThePath) {
  const Status status = WriteFileAtomically(dir_ / "no" / "such" / "file", "x");
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_THAT(status.message(), HasSubstr((dir_ / "no" / "such" / "file").string()));
  EXPECT_THAT(status.message(), HasSubstr("No such file or directory"));
}

TEST_F(AtomicFileTest, RenameOntoAFolderFailsAndLeavesNoTemporary) {
  std::filesystem::create_directories(dir_ / "occupied" / "inside");
  const Status status = WriteFileAtomically(dir_ / "occupied", "x");
  EXPECT_EQ(status.code(), StatusCode::kIoError);
  EXPECT_THAT(status.message(), HasSubstr("rename"));
  EXPECT_THAT(Entries(), ::testing::ElementsAre("occupied"));
}

TEST_F(AtomicFileTest, KilledWriterNeverLeavesAPartialFile) {
  // A child rewrites the file in a loop with two large, distinguishable contents and is killed at a
  // random moment; whatever the moment, the file holds one of the two complete contents.
  const std::string a(1 << 20, 'a'), b(1 << 20, 'b');
  ASSERT_TRUE(WriteFileAtomically(dir_ / "target", a).ok());
  for (int trial = 0; trial < 5; ++trial) {
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
      for (int i = 0; i < 100000; ++i) {
        if (!WriteFileAtomically(dir_ / "target", (i % 2 == 0) ? b : a).ok()) ::_exit(3);
      }
      ::_exit(0);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20 + 15 * trial));
    ASSERT_EQ(::kill(child, SIGKILL), 0);
    int wait_status = 0;
    ASSERT_EQ(::waitpid(child, &wait_status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(wait_status)) << "the writer finished or failed before it was killed";
    const std::string contents = ReadAll(dir_ / "target");
    EXPECT_TRUE(contents == a || contents == b) << "trial " << trial << ": " << contents.size() << " bytes";
  }
  // At most the killed writers' temporaries are left, and the cleanup removes exactly those.
  auto removed = RemoveAbandonedTempFiles(dir_);
  ASSERT_TRUE(removed.ok()) << removed.status().ToString();
  EXPECT_LE(*removed, 5);
  EXPECT_THAT(Entries(), ::testing::ElementsAre("target"));
}

TEST_F(AtomicFileTest, CleanupRemovesOnlyTemporaries) {
  std::ofstream(dir_ / ".config.textproto.tmp-Ab3xYz") << "stale";
  std::ofstream(dir_ / "config.textproto") << "real";
  std::ofstream(dir_ / ".hidden") << "other";
  std::ofstream(dir_ / "notes.tmp-123456") << "not ours: no leading dot";
  auto removed = RemoveAbandonedTempFiles(dir_);
  ASSERT_TRUE(removed.ok());
  EXPECT_EQ(*removed, 1);
  EXPECT_THAT(Entries(), ::testing::ElementsAre(".hidden", "config.textproto", "notes.tmp-123456"));
}

TEST(AtomicFileNameTest, RecognisesOnlyTheTemporaryShape) {
  EXPECT_TRUE(IsAtomicTempFileName(".eval.csv.tmp-a1B2c3"));
  EXPECT_FALSE(IsAtomicTempFileName("eval.csv.tmp-a1B2c3"));
  EXPECT_FALSE(IsAtomicTempFileName(".tmp-a1B2c3"));
  EXPECT_FALSE(IsAtomicTempFileName(".eval.csv"));
}

}  // namespace
}  // namespace rqf
