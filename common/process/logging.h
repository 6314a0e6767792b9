// Process logs: spdlog to standard error from the start, and to a file once the process knows where (its run
// directory). The file gets thread ids, standard error colours.
#pragma once

#include <filesystem>
#include <string>

#include <spdlog/spdlog.h>

#include "common/status.h"

namespace rqf {

// Makes a logger named `process` (e.g. "rqf-actor") that writes to standard error at `level` and up the
// default logger. Info and above are flushed at once, so a killed process leaves its last lines.
void SetUpProcessLogging(const std::string& process, spdlog::level::level_enum level);

// Also log to `file` (appended; its folder is created). kIoError if it cannot be opened.
Status AddLogFile(const std::filesystem::path& file);

}  // namespace rqf
