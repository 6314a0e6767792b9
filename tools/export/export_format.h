// Which file rqf-export writes for --out: ONNX or NumPy .npz, from --format and OUT's extension, so that
// `--out policy.npz` is an .npz archive and a flag that contradicts the name is an error, not a surprise.
#pragma once

#include <filesystem>
#include <string_view>

#include "common/status.h"

namespace rqf {

enum class ExportFormat { kOnnx, kNpz };

// `format_flag` is --format's value ("onnx", "npz"), or "" when it was not given. The format is the one
// --format names, else the one OUT's extension names (".onnx", ".npz", any case), else ONNX.
// kInvalidArgument when --format names one format and the extension the other, or --format is unknown.
StatusOr<ExportFormat> ChooseExportFormat(std::string_view format_flag, const std::filesystem::path& out);

// The file written for --out: OUT itself, or -- when OUT has no extension -- OUT with the format's (".onnx",
// ".npz"), so that the file says what it holds.
std::filesystem::path ExportPath(ExportFormat format, const std::filesystem::path& out);

}  // namespace rqf
