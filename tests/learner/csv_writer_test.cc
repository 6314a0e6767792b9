#include "learner/csv_writer.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "tests/learner/temp_files.h"

namespace rqf {
namespace {

std::filesystem::path TempDir(const std::string& name) { return testing::TempDir("csv", name); }
std::string Read(const std::filesystem::path& path) { return testing::ReadFile(path); }

TEST(CsvWriterTest, WritesTheHeaderOnceAndAppendsRows) {
  const auto dir = TempDir("header");
  {
    auto writer = CsvWriter::Open(dir / "a.csv", {"k", "v"});
    ASSERT_TRUE(writer.ok()) << writer.status().ToString();
    ASSERT_TRUE(writer->AppendRow({"1", "x"}).ok());
    ASSERT_TRUE(writer->AppendRow({"2", "has,comma"}).ok());
  }
  {
    auto writer = CsvWriter::Open(dir / "a.csv", {"k", "v"});
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer->AppendRow({"3", "say \"hi\""}).ok());
  }
  EXPECT_EQ(Read(dir / "a.csv"), "k,v\n1,x\n2,\"has,comma\"\n3,\"say \"\"hi\"\"\"\n");
  std::filesystem::remove_all(dir);
}

TEST(CsvWriterTest, RefusesAFileWithAnotherHeader) {
  const auto dir = TempDir("other");
  { ASSERT_TRUE(CsvWriter::Open(dir / "a.csv", {"k", "v"}).ok()); }
  auto writer = CsvWriter::Open(dir / "a.csv", {"k", "w"});
  EXPECT_EQ(writer.status().code(), StatusCode::kFailedPrecondition);
  std::filesystem::remove_all(dir);
}

TEST(CsvWriterTest, CutsATornLastRowOffWhenReopened) {
  const auto dir = TempDir("torn");
  {
    std::ofstream out(dir / "a.csv");
    out << "k,v\n1,x\n2,y";  // a crash in the middle of row 2
  }
  {
    auto writer = CsvWriter::Open(dir / "a.csv", {"k", "v"});
    ASSERT_TRUE(writer.ok());
    ASSERT_TRUE(writer->AppendRow({"2", "z"}).ok());
  }
  EXPECT_EQ(Read(dir / "a.csv"), "k,v\n1,x\n2,z\n");
  std::filesystem::remove_all(dir);
}

TEST(CsvWriterTest, DropsRowsAfterAKey) {
  const auto dir = TempDir("drop");
  auto writer = CsvWriter::Open(dir / "a.csv", {"k", "v"});
  ASSERT_TRUE(writer.ok());
  for (int k = 1; k <= 5; ++k) ASSERT_TRUE(writer->AppendRow({std::to_string(k), "v"}).ok());
  ASSERT_TRUE(writer->DropRowsAfter(3).ok());
  ASSERT_TRUE(writer->AppendRow({"4", "new"}).ok());
  ASSERT_TRUE(writer->Flush().ok());
  EXPECT_EQ(Read(dir / "a.csv"), "k,v\n1,v\n2,v\n3,v\n4,new\n");
  std::filesystem::remove_all(dir);
}

TEST(CsvWriterTest, DroppingRowsAfterAKeyDropsATornLastRowWhoseKeyIsBelowIt) {
  const auto dir = TempDir("drop_torn");
  auto writer = CsvWriter::Open(dir / "a.csv", {"k", "v"});
  ASSERT_TRUE(writer.ok());
  for (int k = 1; k <= 2; ++k) ASSERT_TRUE(writer->AppendRow({std::to_string(k), "v"}).ok());
  ASSERT_TRUE(writer->Flush().ok());
  {
    std::ofstream out(dir / "a.csv", std::ios::app);
    out << "3,ha";  // row 3 cut short by a full disk
  }
  ASSERT_TRUE(writer->DropRowsAfter(5).ok());
  ASSERT_TRUE(writer->AppendRow({"3", "whole"}).ok());
  ASSERT_TRUE(writer->Flush().ok());
  EXPECT_EQ(Read(dir / "a.csv"), "k,v\n1,v\n2,v\n3,whole\n");
  std::filesystem::remove_all(dir);
}

TEST(CsvWriterTest, FormatsNumbers) {
  EXPECT_EQ(CsvNumber(3), "3");
  EXPECT_EQ(CsvNumber(-0.5), "-0.5");
  EXPECT_EQ(CsvNumber(std::nan("")), "nan");
  EXPECT_EQ(CsvNumber(1.0 / 3.0), "0.333333333");
}

}  // namespace
}  // namespace rqf
