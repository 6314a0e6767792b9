#include "learner/csv_writer.h"
#include "learner/learner_metrics.h"

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

namespace rqf {
namespace {

std::filesystem::path TempDir(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("rqf_csv_" + name + "_" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

std::string Read(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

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

// A run begun before eval.csv had its weights_episode column resumes: its rows go on without it.
TEST(LearnerMetricsTest, AnEvalCsvBegunWithoutWeightsEpisodeGoesOnWithoutIt) {
  const auto dir = TempDir("old_eval");
  const std::string old_header =
      "round,global_episode,version,episodes,mean_return,ci95,stddev,stable_fraction,mean_length,final_test,phase\n";
  {
    std::ofstream out(dir / "eval.csv");
    out << old_header << "1,4,1,3,20,24.8,10,0.5,100,0,0\n";
  }
  {
    auto metrics = LearnerMetrics::Open(dir, /*num_agents=*/4, /*reject_reasons=*/{});
    ASSERT_TRUE(metrics.ok()) << metrics.status().ToString();
    EvalRoundResult result;
    result.request.round_id = 2;
    result.request.global_episode = 8;
    result.request.pinned_version = 5;
    result.request.weights_episode = 7;
    result.episodes = 1;
    ASSERT_TRUE(metrics->AppendEval(result).ok());
  }
  const std::string text = Read(dir / "eval.csv");
  EXPECT_EQ(text.substr(0, old_header.size()), old_header);
  EXPECT_NE(text.find("\n2,8,5,1,"), std::string::npos) << text;
  EXPECT_EQ(text.find(",7\n"), std::string::npos) << text;
  // A new run has the column, last.
  const auto fresh = TempDir("new_eval");
  {
    auto metrics = LearnerMetrics::Open(fresh, 4, {});
    ASSERT_TRUE(metrics.ok());
    EvalRoundResult result;
    result.request.round_id = 1;
    result.request.weights_episode = 7;
    result.episodes = 1;
    ASSERT_TRUE(metrics->AppendEval(result).ok());
  }
  const std::string fresh_text = Read(fresh / "eval.csv");
  EXPECT_EQ(fresh_text.substr(0, fresh_text.find('\n')),
            "round,global_episode,version,episodes,mean_return,ci95,stddev,stable_fraction,mean_length,final_test,"
            "phase,weights_episode");
  EXPECT_EQ(fresh_text.substr(fresh_text.size() - 3), ",7\n");
  std::filesystem::remove_all(dir);
  std::filesystem::remove_all(fresh);
}

}  // namespace
}  // namespace rqf
