// One-line JSON objects on standard output ({"event":"ready",...}, {"event":"final",...}): the machine-readable
// events that launchers, benchmarks and tests read from the processes, apart from the human logs on stderr.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace rqf {

// `text` as the inside of a JSON string.
inline std::string JsonEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (char c : text) {
    if (c == '"' || c == '\\') {
      out += '\\';
      out += c;
    } else if (static_cast<unsigned char>(c) < 0x20) {
      char buffer[8];
      std::snprintf(buffer, sizeof(buffer), "\\u%04x", c);
      out += buffer;
    } else {
      out += c;
    }
  }
  return out;
}

// Builds {"k":v,...} in the order the fields are added.
class JsonLine {
 public:
  JsonLine& Add(std::string_view key, std::string_view value) {
    return Raw(key, "\"" + JsonEscape(value) + "\"");
  }
  JsonLine& Add(std::string_view key, const char* value) { return Add(key, std::string_view(value)); }
  JsonLine& Add(std::string_view key, bool value) { return Raw(key, value ? "true" : "false"); }
  JsonLine& Add(std::string_view key, int64_t value) { return Raw(key, std::to_string(value)); }
  JsonLine& Add(std::string_view key, uint64_t value) { return Raw(key, std::to_string(value)); }
  JsonLine& Add(std::string_view key, int value) { return Add(key, int64_t(value)); }
  JsonLine& Add(std::string_view key, uint32_t value) { return Add(key, uint64_t(value)); }
  // Non-finite numbers have no JSON spelling: null.
  JsonLine& Add(std::string_view key, double value) {
    if (!std::isfinite(value)) return Raw(key, "null");
    char buffer[32];
    std::snprintf(buffer, sizeof(buffer), "%.6g", value);
    return Raw(key, buffer);
  }
  // `json` must already be a JSON value (an object built by another JsonLine, say).
  JsonLine& Raw(std::string_view key, std::string_view json) {
    body_ += body_.empty() ? "{" : ",";
    body_ += "\"" + JsonEscape(key) + "\":";
    body_ += json;
    return *this;
  }
  std::string str() const { return body_.empty() ? "{}" : body_ + "}"; }
  // Writes the line to standard output and flushes it (a reader may be waiting for it).
  void Print() const {
    std::printf("%s\n", str().c_str());
    std::fflush(stdout);
  }

 private:
  std::string body_;
};

}  // namespace rqf
