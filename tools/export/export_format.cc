#include "tools/export/export_format.h"

#include <algorithm>
#include <cctype>
#include <optional>
#include <string>

namespace rqf {
namespace {

std::optional<ExportFormat> FormatNamed(std::string name) {
  std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
  if (name == "onnx") return ExportFormat::kOnnx;
  if (name == "npz") return ExportFormat::kNpz;
  return std::nullopt;
}

}  // namespace

StatusOr<ExportFormat> ChooseExportFormat(std::string_view format_flag, const std::filesystem::path& out) {
  std::string extension = out.extension().string();
  if (!extension.empty()) extension.erase(0, 1);  // ".npz" -> "npz"
  const std::optional<ExportFormat> by_name = FormatNamed(extension);
  if (format_flag.empty()) return by_name.value_or(ExportFormat::kOnnx);
  const std::optional<ExportFormat> by_flag = FormatNamed(std::string(format_flag));
  if (!by_flag)
    return InvalidArgumentError("--format " + std::string(format_flag) + ": expected onnx or npz");
  if (by_name && *by_name != *by_flag) {
    return InvalidArgumentError("--format " + std::string(format_flag) + " contradicts --out " +
                                out.string() + " (an ." + extension +
                                " name): give a matching name, or leave out --format");
  }
  return *by_flag;
}

std::filesystem::path ExportPath(ExportFormat format, const std::filesystem::path& out) {
  if (out.has_extension()) return out;
  std::filesystem::path path = out;
  path += format == ExportFormat::kNpz ? ".npz" : ".onnx";
  return path;
}

}  // namespace rqf
