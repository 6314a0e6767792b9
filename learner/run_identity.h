// The run id: the name every sample, weights version and checkpoint of one run carries, so that data of
// another run (an old actor, a second run on the same domain) is recognised and rejected. A fresh run
// draws a new one; a resumed run must keep it, so it is stored in the run directory.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>

#include "common/status.h"

namespace rqf {

// File name of the run id inside a run directory (one line of text).
inline constexpr std::string_view kRunIdFileName = "run_id";

// A new id "<run_name>-<UTC yyyymmddThhmmss>-<8 hex digits of randomness>", unique across restarts.
std::string NewRunId(std::string_view run_name);

// File name of the mark a learner leaves in its run directory when the run is complete (every training episode and
// the final tests done): one JSON line with the run id and its counters. `--resume` of a complete run does nothing.
inline constexpr std::string_view kRunCompleteFileName = "complete.json";

// Whether the run in `run_dir` is complete (its learner left the mark).
inline bool RunIsComplete(const std::filesystem::path& run_dir) {
  std::error_code ec;
  return std::filesystem::is_regular_file(run_dir / kRunCompleteFileName, ec);
}

// The id stored in `run_dir`; kNotFound if there is none, kDataLoss if the file is empty or malformed.
StatusOr<std::string> ReadRunId(const std::filesystem::path& run_dir);

// Stores `run_id` in `run_dir` atomically. REQUIRES: `run_dir` exists.
Status WriteRunId(const std::filesystem::path& run_dir, std::string_view run_id);

// For --resume: kInvalidArgument naming `run_dir` if it holds no run (no run id file: not a run directory, or one
// whose learner never started), so that the message is about the folder, not about a config file it lacks.
Status CheckHoldsARun(const std::filesystem::path& run_dir);

// Where a NEW run goes, the same for every entry point (rqf-launch, rqf-learner, rqf-train), so that no run is
// written over another: `asked` (--run-dir) if given, refused (kInvalidArgument) when it holds a run already;
// else `default_dir` (the config's run.root_dir/run.name), or -- when that holds a run -- the first free
// "<default_dir>-2", "-3", ... . A directory "holds a run" when it has a run id file.
StatusOr<std::filesystem::path> NewRunDirectory(const std::filesystem::path& default_dir,
                                                const std::filesystem::path& asked);

}  // namespace rqf
