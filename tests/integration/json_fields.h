// Fields of the one-line JSON events the rqf processes print ({"event":"final",...}), for the tests that run
// them. Flat objects only; a missing key gives nullopt or "".
#pragma once

#include <cstdlib>
#include <optional>
#include <string>

namespace rqf::json_fields {

inline std::optional<long long> JsonInt(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return std::nullopt;
  return std::strtoll(line.c_str() + at + needle.size(), nullptr, 10);
}

inline std::optional<double> JsonNumber(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return std::nullopt;
  return std::strtod(line.c_str() + at + needle.size(), nullptr);
}

inline std::optional<bool> JsonBool(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return std::nullopt;
  return line.compare(at + needle.size(), 4, "true") == 0;
}

inline std::string JsonString(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":\"";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return "";
  const size_t start = at + needle.size();
  return line.substr(start, line.find('"', start) - start);
}

// The object after "key": as text, e.g. "{\"a\":1}" (not nested), or "".
inline std::string JsonObject(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":{";
  const size_t at = line.find(needle);
  if (at == std::string::npos) return "";
  const size_t start = at + needle.size() - 1;
  return line.substr(start, line.find('}', start) - start + 1);
}

}  // namespace rqf::json_fields
