// CsvWriter: an append-only CSV file with a header row, for the run's metrics (train.csv, eval.csv,
// learner.csv), readable by pandas and spreadsheets while the run is going.
//
// Crash safety: rows are only ever appended, so a crash can lose at most the rows not yet flushed and
// leave at most the last line torn; earlier rows are never rewritten. Opening an existing file checks
// that its header is the expected one and cuts a torn last line (no trailing newline) off, so a resumed
// run continues with whole rows. Flush() hands the rows to the kernel and fsyncs them.
//
// Thread safety: none (the learner guards it).
#pragma once

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "common/status.h"

namespace rqf {

class CsvWriter {
 public:
  // Opens `path` for appending, creating it with `columns` as header if it does not exist or is empty.
  // kFailedPrecondition if it exists with another header; kIoError if it cannot be opened.
  static StatusOr<CsvWriter> Open(const std::filesystem::path& path, std::vector<std::string> columns);

  CsvWriter(CsvWriter&& other) noexcept;
  CsvWriter& operator=(CsvWriter&& other) noexcept;
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;
  ~CsvWriter();  // flushes

  const std::vector<std::string>& columns() const { return columns_; }
  const std::filesystem::path& path() const { return path_; }

  // Appends one row. REQUIRES: fields.size() == columns().size() (dies otherwise: a programmer error).
  // Fields are written as given; a field holding ',', '"' or a newline is quoted.
  Status AppendRow(const std::vector<std::string>& fields);
  // fflush + fsync.
  Status Flush();

  // Removes, atomically, every row whose first field parses as an integer greater than `last_key`
  // (e.g. the rows of episodes after the checkpoint a run resumes from), then reopens for appending.
  Status DropRowsAfter(int64_t last_key);
  // The same for the rows whose key `drop` says (a row whose first field is no integer is kept).
  Status DropRows(const std::function<bool(int64_t key)>& drop);

 private:
  CsvWriter(std::filesystem::path path, std::vector<std::string> columns, std::FILE* file)
      : path_(std::move(path)), columns_(std::move(columns)), file_(file) {}

  std::filesystem::path path_;
  std::vector<std::string> columns_;
  std::FILE* file_ = nullptr;
};

// Formats a number for a CSV field: integers as such, doubles with up to 9 significant digits,
// NaN as "nan".
std::string CsvNumber(double value);

}  // namespace rqf
