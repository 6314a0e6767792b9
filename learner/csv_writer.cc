#include "learner/csv_writer.h"

#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <sstream>

#include <spdlog/spdlog.h>

#include "common/atomic_file.h"

namespace rqf {
namespace {

std::string JoinRow(const std::vector<std::string>& fields) {
  std::string line;
  for (size_t i = 0; i < fields.size(); ++i) {
    if (i > 0) line += ',';
    const std::string& f = fields[i];
    if (f.find_first_of(",\"\n\r") == std::string::npos) {
      line += f;
    } else {
      line += '"';
      for (char c : f) {
        if (c == '"') line += '"';
        line += c;
      }
      line += '"';
    }
  }
  line += '\n';
  return line;
}

Status ReadWhole(const std::filesystem::path& path, std::string* contents) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return IoError("cannot read " + path.string() + ": " + std::strerror(errno));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  *contents = buffer.str();
  return Status::Ok();
}

}  // namespace

std::string CsvNumber(double value) {
  if (std::isnan(value)) return "nan";
  if (std::isinf(value)) return value > 0 ? "inf" : "-inf";
  if (value == std::floor(value) && std::fabs(value) < 1e15) return std::to_string(int64_t(value));
  char text[32];
  std::snprintf(text, sizeof(text), "%.9g", value);
  return text;
}

StatusOr<CsvWriter> CsvWriter::Open(const std::filesystem::path& path, std::vector<std::string> columns) {
  const std::string header = JoinRow(columns);
  std::error_code ec;
  const bool exists = std::filesystem::exists(path, ec) && std::filesystem::file_size(path, ec) > 0;
  if (exists) {
    std::string contents;
    RQF_RETURN_IF_ERROR(ReadWhole(path, &contents));
    if (contents.compare(0, header.size(), header) != 0) {
      return FailedPreconditionError(path.string() + " exists with another header than '" +
                                     header.substr(0, header.size() - 1) + "'");
    }
    if (contents.back() != '\n') {
      // A torn last row (a crash in mid-write): keep only whole rows.
      const size_t keep = contents.rfind('\n') + 1;
      spdlog::warn("{}: dropping a torn last row of {} bytes", path.string(), contents.size() - keep);
      std::filesystem::resize_file(path, keep, ec);
      if (ec) return IoError("cannot truncate " + path.string() + ": " + ec.message());
    }
  }
  std::FILE* file = std::fopen(path.c_str(), "a");
  if (file == nullptr) return IoError("cannot open " + path.string() + ": " + std::strerror(errno));
  CsvWriter writer(path, std::move(columns), file);
  if (!exists) {
    if (std::fputs(header.c_str(), file) < 0) return IoError("cannot write " + path.string());
    RQF_RETURN_IF_ERROR(writer.Flush());
  }
  return writer;
}

CsvWriter::CsvWriter(CsvWriter&& other) noexcept
    : path_(std::move(other.path_)), columns_(std::move(other.columns_)), file_(other.file_) {
  other.file_ = nullptr;
}

CsvWriter& CsvWriter::operator=(CsvWriter&& other) noexcept {
  if (this != &other) {
    if (file_ != nullptr) std::fclose(file_);
    path_ = std::move(other.path_);
    columns_ = std::move(other.columns_);
    file_ = other.file_;
    other.file_ = nullptr;
  }
  return *this;
}

CsvWriter::~CsvWriter() {
  if (file_ != nullptr) {
    (void)Flush();
    std::fclose(file_);
  }
}

Status CsvWriter::AppendRow(const std::vector<std::string>& fields) {
  if (fields.size() != columns_.size()) {
    spdlog::critical("CsvWriter {}: a row of {} fields for {} columns", path_.string(), fields.size(),
                     columns_.size());
    std::abort();
  }
  if (file_ == nullptr) return IoError(path_.string() + " is not open");
  if (std::fputs(JoinRow(fields).c_str(), file_) < 0) {
    return IoError("cannot write " + path_.string() + ": " + std::strerror(errno));
  }
  return Status::Ok();
}

Status CsvWriter::Flush() {
  if (file_ == nullptr) return Status::Ok();
  if (std::fflush(file_) != 0 || ::fsync(::fileno(file_)) != 0) {
    return IoError("cannot flush " + path_.string() + ": " + std::strerror(errno));
  }
  return Status::Ok();
}

Status CsvWriter::DropRowsAfter(int64_t last_key) {
  return DropRows([last_key](int64_t key) { return key > last_key; });
}

Status CsvWriter::DropRows(const std::function<bool(int64_t key)>& drop) {
  RQF_RETURN_IF_ERROR(Flush());
  std::string contents;
  RQF_RETURN_IF_ERROR(ReadWhole(path_, &contents));
  std::string kept;
  size_t start = 0;
  bool header = true;
  while (start < contents.size()) {
    const size_t end = contents.find('\n', start);
    if (end == std::string::npos) {
      // A torn last row (a write the disk cut short): not a row, whatever its key, and the next row must not
      // be appended to it.
      spdlog::warn("{}: dropping a torn last row of {} bytes", path_.string(), contents.size() - start);
      break;
    }
    const std::string line = contents.substr(start, end - start + 1);
    start = end + 1;
    if (!header) {
      char* parse_end = nullptr;
      const long long key = std::strtoll(line.c_str(), &parse_end, 10);
      if (parse_end != line.c_str() && drop(key)) continue;
    }
    header = false;
    kept += line;
  }
  std::fclose(file_);
  file_ = nullptr;
  RQF_RETURN_IF_ERROR(WriteFileAtomically(path_, kept));
  file_ = std::fopen(path_.c_str(), "a");
  if (file_ == nullptr) return IoError("cannot reopen " + path_.string() + ": " + std::strerror(errno));
  return Status::Ok();
}

}  // namespace rqf
