#include "tools/launch/run_progress.h"

#include <algorithm>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

namespace rqf {
namespace {

std::vector<std::string> SplitCsvLine(const std::string& line) {
  std::vector<std::string> cells;
  std::stringstream stream(line);
  std::string cell;
  while (std::getline(stream, cell, ',')) cells.push_back(cell);
  return cells;
}

// 12345.6 -> "12,346"
std::string WithThousands(double value) {
  const long long n = std::llround(value);
  std::string digits = std::to_string(n < 0 ? -n : n);
  for (int i = int(digits.size()) - 3; i > 0; i -= 3) digits.insert(size_t(i), ",");
  return (n < 0 ? "-" : "") + digits;
}

}  // namespace

void EtaEstimator::Observe(int64_t episodes, double seconds) {
  if (episodes > 0 && !first_) first_ = std::make_pair(episodes, seconds);
  last_ = {episodes, seconds};
}

std::optional<double> EtaEstimator::SecondsLeft(int64_t total_episodes) const {
  if (!first_) return std::nullopt;
  const double episodes = double(last_.first - first_->first);
  const double seconds = last_.second - first_->second;
  if (episodes <= 0 || seconds <= 0) return std::nullopt;
  const double left = double(std::max<int64_t>(0, total_episodes - last_.first));
  return left * seconds / episodes;
}

std::string FormatDuration(std::optional<double> seconds) {
  if (!seconds || !std::isfinite(*seconds)) return "-";
  const long long total = std::llround(std::max(0.0, *seconds));
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%lld:%02lld:%02lld", total / 3600, (total / 60) % 60, total % 60);
  return buffer;
}

std::string FormatProgress(const ProgressSnapshot& s, std::optional<double> eta_seconds) {
  std::string line;
  char buffer[96];
  // Episodes granted insert credit before the learner reached the total may still finish after it: they are
  // counted apart, so the run's own count never passes its total.
  const int64_t counted = s.total_episodes > 0 ? std::min(s.global_episodes, s.total_episodes) : s.global_episodes;
  const int64_t beyond = s.global_episodes - counted;
  const double percent = s.total_episodes > 0 ? 100.0 * double(counted) / double(s.total_episodes) : 0;
  std::snprintf(buffer, sizeof(buffer), "episodes %lld/%lld (%.0f%%)", (long long)counted,
                (long long)s.total_episodes, percent);
  line += buffer;
  if (beyond > 0) line += " +" + std::to_string(beyond) + " begun before the end";
  line += s.phase == 0 ? " warm-up" : "";
  line += s.paused ? " paused" : "";
  if (s.run_complete) {
    // The learner's heartbeat rates are over its last second, which at the end is the final test (no env
    // steps): the mean over the launch's time says more, and says so (the learner's final log line gives its
    // mean over its own time, a little shorter).
    const int64_t base = std::max<int64_t>(0, s.launch_env_steps_base);
    const double mean = s.seconds > 0 ? double(s.global_env_steps - base) / s.seconds : 0;
    line += " | " + WithThousands(mean) + (base > 0 ? " env steps/s over this launch" : " env steps/s over the run");
  } else {
    line += " | " + WithThousands(s.env_steps_per_s) + " env steps/s";
    line += " | " + WithThousands(s.updates_per_s) + " updates/s";
  }
  if (s.last_eval_mean) {
    std::snprintf(buffer, sizeof(buffer), " | eval %.1f ± %.1f (round %lld)", *s.last_eval_mean,
                  s.last_eval_ci95.value_or(0), (long long)s.last_eval_round);
    line += buffer;
  } else {
    line += " | eval -";
  }
  if (s.run_complete) {
    // The actors exit when the run is complete: their count then says nothing.
    line += " | done";
    if (s.actor_restarts > 0) line += " (" + std::to_string(s.actor_restarts) + " actor restarts)";
  } else {
    line += " | " + std::to_string(s.live_actors) + (s.live_actors == 1 ? " actor" : " actors");
    if (s.actor_restarts > 0) line += " (" + std::to_string(s.actor_restarts) + " restarts)";
  }
  if (s.learner_restarts > 0) line += " | learner restarts " + std::to_string(s.learner_restarts);
  line += " | " + (s.run_complete ? "in " + FormatDuration(s.seconds) : "ETA " + FormatDuration(eta_seconds));
  return line;
}

std::optional<EvalRow> ReadLastEvalRow(const std::filesystem::path& eval_csv) {
  std::ifstream in(eval_csv);
  if (!in) return std::nullopt;
  std::string header_line, line, last;
  if (!std::getline(in, header_line)) return std::nullopt;
  // Only complete lines: the writer may be in the middle of one.
  while (std::getline(in, line)) {
    if (!in.eof()) last = line;
  }
  if (last.empty()) return std::nullopt;
  const std::vector<std::string> header = SplitCsvLine(header_line), row = SplitCsvLine(last);
  EvalRow result;
  bool has_mean = false;
  for (size_t i = 0; i < header.size() && i < row.size(); ++i) {
    try {
      if (header[i] == "round") result.round = std::stoll(row[i]);
      if (header[i] == "mean_return") {
        result.mean_return = std::stod(row[i]);
        has_mean = true;
      }
      if (header[i] == "ci95") result.ci95 = std::stod(row[i]);
    } catch (const std::exception&) {
      return std::nullopt;
    }
  }
  if (!has_mean) return std::nullopt;
  return result;
}

}  // namespace rqf
