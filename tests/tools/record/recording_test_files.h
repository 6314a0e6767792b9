// A scratch folder per test and the small recording the writer and reader tests share.
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "idl/recording.pb.h"
#include "tests/tools/record/recording_samples.h"
#include "tools/record/recording_convert.h"

namespace rqf::testing {

class RecordingFilesTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = std::filesystem::temp_directory_path() /
           ("rqf_recording_" + std::to_string(getpid()) + "_" + info->test_suite_name() + "_" + info->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }

  std::filesystem::path dir_;
};

// The records of a small recording: each type, in an interleaved order.
inline std::vector<recording::Record> SmallRecords() {
  std::vector<recording::Record> records;
  for (uint32_t i = 0; i < 6; ++i) {
    recording::Record record;
    record.set_receive_time_ns(int64_t(i) * 1000003);
    switch (i % 3) {
      case 0:
        *record.mutable_control() = ToRecording(MakeControl(i));
        break;
      case 1:
        *record.mutable_transitions() = ToRecording(MakeBatch(i, 1 + i % 2));
        break;
      default:
        *record.mutable_episode() = ToRecording(MakeEpisode(i));
        break;
    }
    records.push_back(record);
  }
  return records;
}

inline std::string ReadBytes(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

inline void WriteBytes(const std::filesystem::path& path, const std::string& bytes) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), std::streamsize(bytes.size()));
}

}  // namespace rqf::testing
