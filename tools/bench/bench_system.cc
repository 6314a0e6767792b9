// rqf-bench-system: the whole system end to end on this machine, with the paper's networks and update
// schedule -- the learner and N train actors as real processes over DDS (what rqf-launch runs), against the
// same work wired as threads of one process with no transport (the in-process mode, tools/train).
//
// Per N in --actors (default 1, 2) and per mode, --repeats runs of configs/paper-rqf.textproto with
// total_training_episodes = --episodes, no evaluation, the malfunction halfway; measured over the training
// window (from the 100th update to 95% of the episodes, so that process start, DDS discovery and the
// warm-up do not count):
//   env_steps_per_s     joint transitions inserted into replay per second (one per env step)
//   updates_per_s       learner updates per second (batch 512, 3x256, RQF)
//   weights latency     Params written by the learner -> taken into an actor's inbox (DDS only), median and
//                       p99 over all Params of the run, the worst actor reported
//   policy_lag          mean weights versions between a batch's acting version and the newest (learner.csv)
//   transitions_lost    env steps the actors sent that the learner did not insert or reject
// transport_overhead = 1 - DDS env steps/s / in-process env steps/s at the same N.
// Prints a table, then one JSON object as the last line; the top-level numbers are those of N = 2 (the
// paper config's actors), medians over the repeats.
#include <fmt/core.h>
#include <spdlog/spdlog.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "common/config/config_loader.h"
#include "common/config/config_override.h"
#include "common/process/command_line.h"
#include "common/process/json_line.h"
#include "common/transport/participant_config.h"
#include "tools/bench/blas_kernel.h"
#include "tools/bench/cpu_info.h"
#include "tools/bench/median.h"
#include "tools/launch/launcher.h"
#include "tools/train/in_process_run.h"

#ifndef RQF_SOURCE_DIR
#error "RQF_SOURCE_DIR must name the source tree"
#endif
#ifndef RQF_LEARNER_BINARY
#error "RQF_LEARNER_BINARY must name the rqf-learner executable"
#endif
#ifndef RQF_ACTOR_BINARY
#error "RQF_ACTOR_BINARY must name the rqf-actor executable"
#endif

namespace rqf {
namespace {

struct Options {
  // Defaults sized to finish within ~10 min on a 2-core AVX2 machine (12 runs of ~40 s; the learner's update
  // takes 18-25 ms there, 7.6 ms with AVX-512): --actors 1 2 4 --episodes 400 measure more.
  std::vector<int> actors = {1, 2};
  int repeats = 3;
  int episodes = 200;
  int update_threads = 1;
  std::string config = std::string(RQF_SOURCE_DIR) + "/configs/paper-rqf.textproto";
  std::string work_dir;
  std::string blas_kernel = "auto";
};

// One run's measurements.
struct RunResult {
  double env_steps_per_s = 0;
  double updates_per_s = 0;
  double weights_latency_ms_p50 = 0;  // worst actor; DDS only
  double weights_latency_ms_p99 = 0;
  double policy_lag = 0;
  int64_t transitions_lost = 0;
  int64_t env_steps = 0;
  double seconds = 0;
};

// (seconds, env steps, updates, episodes) along a run.
struct Sample {
  double t = 0;
  int64_t env_steps = 0;
  int64_t updates = 0;
  int64_t episodes = 0;
};

// Rates over the training window of `samples`: from the first sample with >= 100 updates to the last with
// <= 95% of the episodes.
std::pair<double, double> WindowRates(const std::vector<Sample>& samples, int64_t total_episodes) {
  const Sample* first = nullptr;
  const Sample* last = nullptr;
  for (const Sample& s : samples) {
    if (!first && s.updates >= 100) first = &s;
    if (first && s.episodes <= total_episodes * 95 / 100) last = &s;
  }
  if (!first || !last || last->t <= first->t) return {0, 0};
  const double dt = last->t - first->t;
  return {double(last->env_steps - first->env_steps) / dt, double(last->updates - first->updates) / dt};
}

std::vector<std::string> ReadLines(const std::filesystem::path& file) {
  std::vector<std::string> lines;
  std::ifstream in(file);
  std::string line;
  while (std::getline(in, line)) lines.push_back(line);
  return lines;
}
std::string LastLineStarting(const std::filesystem::path& file, const std::string& prefix) {
  std::string found;
  for (const std::string& line : ReadLines(file)) {
    if (line.rfind(prefix, 0) == 0) found = line;
  }
  return found;
}
double JsonNumber(const std::string& line, const std::string& key) {
  const std::string needle = "\"" + key + "\":";
  const size_t at = line.find(needle);
  return at == std::string::npos ? 0 : std::strtod(line.c_str() + at + needle.size(), nullptr);
}

// Mean policy_lag over learner.csv rows with >= 100 updates.
double MeanPolicyLag(const std::filesystem::path& learner_csv) {
  const std::vector<std::string> lines = ReadLines(learner_csv);
  if (lines.empty()) return 0;
  auto split = [](const std::string& line) {
    std::vector<std::string> cells;
    std::stringstream stream(line);
    std::string cell;
    while (std::getline(stream, cell, ',')) cells.push_back(cell);
    return cells;
  };
  const std::vector<std::string> header = split(lines[0]);
  const auto column = [&](const std::string& name) {
    return size_t(std::find(header.begin(), header.end(), name) - header.begin());
  };
  const size_t lag = column("policy_lag"), updates = column("updates");
  double sum = 0;
  int count = 0;
  for (size_t i = 1; i < lines.size(); ++i) {
    const std::vector<std::string> row = split(lines[i]);
    if (lag >= row.size() || updates >= row.size() || std::stoll(row[updates]) < 100) continue;
    sum += std::stod(row[lag]);
    ++count;
  }
  return count > 0 ? sum / count : 0;
}

std::vector<std::string> Overrides(const Options& o, int actors, int run_index, const std::filesystem::path& dir) {
  return {"total_training_episodes=" + std::to_string(o.episodes),
          "schedule.event[0].at_episode=" + std::to_string(o.episodes / 2),
          "evaluation.every_episodes=0",
          "evaluation.final_test_episodes=0",
          "actors.num_eval_actors=0",
          "actors.num_train_actors=" + std::to_string(actors),
          "learner.checkpoint_every_updates=100000000",
          "run.root_dir=\"" + dir.string() + "\"",
          "run.name=\"run" + std::to_string(run_index) + "\"",
          "transport.domain_id=" + std::to_string(100 + (getpid() + run_index) % 100),
          "transport.topic_prefix=\"rqfbench" + std::to_string(getpid()) + "_" + std::to_string(run_index) + "\""};
}

StatusOr<RunResult> RunDds(const Options& o, const config::RunConfig& config,
                           const std::vector<std::string>& overrides) {
  LauncherOptions options;
  options.learner_binary = RQF_LEARNER_BINARY;
  options.actor_binary = RQF_ACTOR_BINARY;
  options.config_path = o.config;
  options.config_overrides = overrides;
  options.run_dir = RunDirectory(config);
  options.log_level = "warn";
  options.learner_flags = {"--update-threads", std::to_string(o.update_threads)};
  options.show_progress = false;
  options.max_restarts = 0;
  options.max_learner_restarts = 0;
  std::vector<Sample> samples;
  // The heartbeat's updates/s is a rate; integrate it to an update count.
  double updates = 0, last_t = 0;
  options.on_progress = [&](const ProgressSnapshot& s) {
    updates += s.updates_per_s * (s.seconds - last_t);
    last_t = s.seconds;
    samples.push_back({s.seconds, s.global_env_steps, int64_t(updates), s.global_episodes});
  };
  Launcher launcher(config, options, ParticipantOptionsFromConfig(config.transport(), "rqf-bench-system"));
  RQF_RETURN_IF_ERROR(launcher.Run());
  if (!launcher.summary().completed) return InternalError("the run did not complete");
  RunResult r;
  std::tie(r.env_steps_per_s, r.updates_per_s) = WindowRates(samples, o.episodes);
  const std::filesystem::path dir = options.run_dir;
  const std::string learner_final = LastLineStarting(dir / "logs" / "learner.stderr.log", "{\"event\":\"final\"");
  int64_t sent = 0;
  for (int i = 0; i < config.actors().num_train_actors(); ++i) {
    const std::string final_line =
        LastLineStarting(dir / "logs" / ("actor-train-" + std::to_string(i) + ".log"), "{\"event\":\"final\"");
    sent += int64_t(JsonNumber(final_line, "steps_sent"));
    r.weights_latency_ms_p50 = std::max(r.weights_latency_ms_p50, JsonNumber(final_line, "weights_latency_ms_p50"));
    r.weights_latency_ms_p99 = std::max(r.weights_latency_ms_p99, JsonNumber(final_line, "weights_latency_ms_p99"));
  }
  r.env_steps = int64_t(JsonNumber(learner_final, "env_steps"));
  // (A rejected batch would count as lost here; the runs have none: the learner's rejected_total is 0.)
  r.transitions_lost = sent - r.env_steps;
  r.policy_lag = MeanPolicyLag(dir / "learner.csv");
  r.seconds = launcher.summary().seconds;
  return r;
}

StatusOr<RunResult> RunInProcessMode(const Options& o, const config::RunConfig& config) {
  InProcessOptions options;
  options.run_dir = RunDirectory(config);
  options.update_threads = o.update_threads;
  options.progress_every = std::chrono::milliseconds(100);
  std::vector<Sample> samples;
  options.on_progress = [&](const InProcessProgress& p) {
    samples.push_back({p.seconds, p.learner.env_steps, p.learner.updates, p.learner.global_episodes});
  };
  RQF_ASSIGN_OR_RETURN(const InProcessResult result, RunInProcess(config, options));
  RunResult r;
  std::tie(r.env_steps_per_s, r.updates_per_s) = WindowRates(samples, o.episodes);
  r.env_steps = result.learner.env_steps;
  r.transitions_lost = result.traffic.steps_sent - result.traffic.steps_accepted - result.traffic.steps_rejected;
  r.policy_lag = MeanPolicyLag(options.run_dir / "learner.csv");
  r.seconds = result.seconds;
  return r;
}

using bench::Median;

struct Row {
  int actors = 0;
  std::vector<RunResult> dds, in_process;
};

Status Run(const Options& o) {
  const std::filesystem::path dir =
      o.work_dir.empty() ? std::filesystem::temp_directory_path() / ("rqf-bench-system-" + std::to_string(getpid()))
                         : std::filesystem::path(o.work_dir);
  std::filesystem::remove_all(dir);
  std::vector<Row> rows;
  int run_index = 0;
  const int total_runs = int(o.actors.size()) * o.repeats * 2;
  const auto started = std::chrono::steady_clock::now();
  for (int n : o.actors) {
    Row row;
    row.actors = n;
    for (int rep = 0; rep < o.repeats; ++rep) {
      for (bool dds : {true, false}) {  // interleaved, so that a slow spell of the machine hits both
        const std::vector<std::string> overrides = Overrides(o, n, run_index++, dir);
        RQF_ASSIGN_OR_RETURN(const config::RunConfig config, LoadRunConfig(o.config, overrides));
        RQF_ASSIGN_OR_RETURN(const RunResult r, dds ? RunDds(o, config, overrides) : RunInProcessMode(o, config));
        spdlog::info("{} actors, {} run {}: {:.0f} env steps/s, {:.1f} updates/s, weights {:.2f} / {:.2f} ms, lag "
                     "{:.2f}, lost {}, {:.1f} s",
                     n, dds ? "DDS" : "in-process", rep + 1, r.env_steps_per_s, r.updates_per_s,
                     r.weights_latency_ms_p50, r.weights_latency_ms_p99, r.policy_lag, r.transitions_lost, r.seconds);
        (dds ? row.dds : row.in_process).push_back(r);
        // Progress and an ETA from the mean time per run so far (the runs are of the same length).
        const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
        spdlog::info("rqf-bench-system: run {}/{} done, {:.0f} s elapsed, ETA {:.0f} s", run_index, total_runs,
                     elapsed, elapsed / run_index * (total_runs - run_index));
        std::filesystem::remove_all(RunDirectory(config));
      }
    }
    rows.push_back(std::move(row));
  }

  auto median = [](const std::vector<RunResult>& runs, double RunResult::*field) {
    std::vector<double> v;
    for (const RunResult& r : runs) v.push_back(r.*field);
    return Median(v);
  };
  fmt::print("\n{:>6} | {:>14} {:>14} {:>9} | {:>12} {:>12} | {:>11} {:>11} | {:>9} | {:>5}\n", "actors",
             "DDS steps/s", "in-proc st/s", "overhead", "DDS upd/s", "in-proc up/s", "weights p50", "weights p99",
             "lag", "lost");
  JsonLine json;
  int headline_actors = 0;
  std::string results = "[";
  for (const Row& row : rows) {
    const double dds_steps = median(row.dds, &RunResult::env_steps_per_s);
    const double local_steps = median(row.in_process, &RunResult::env_steps_per_s);
    const double overhead = local_steps > 0 ? 1.0 - dds_steps / local_steps : 0;
    int64_t lost = 0;
    for (const auto* runs : {&row.dds, &row.in_process}) {
      for (const RunResult& r : *runs) lost += r.transitions_lost;
    }
    const double p50 = median(row.dds, &RunResult::weights_latency_ms_p50);
    const double p99 = median(row.dds, &RunResult::weights_latency_ms_p99);
    fmt::print("{:>6} | {:>14.0f} {:>14.0f} {:>8.1f}% | {:>12.1f} {:>12.1f} | {:>8.2f} ms {:>8.2f} ms | {:>9.2f} | {:>5}\n",
               row.actors, dds_steps, local_steps, 100 * overhead, median(row.dds, &RunResult::updates_per_s),
               median(row.in_process, &RunResult::updates_per_s), p50, p99, median(row.dds, &RunResult::policy_lag),
               lost);
    JsonLine r;
    r.Add("actors", row.actors)
        .Add("env_steps_per_s", dds_steps)
        .Add("in_process_env_steps_per_s", local_steps)
        .Add("updates_per_s", median(row.dds, &RunResult::updates_per_s))
        .Add("in_process_updates_per_s", median(row.in_process, &RunResult::updates_per_s))
        .Add("transitions_per_s", dds_steps)
        .Add("weights_latency_ms_p50", p50)
        .Add("weights_latency_ms_p99", p99)
        .Add("policy_lag", median(row.dds, &RunResult::policy_lag))
        .Add("in_process_policy_lag", median(row.in_process, &RunResult::policy_lag))
        .Add("transport_overhead", overhead)
        .Add("transitions_lost", lost);
    results += (results.size() > 1 ? "," : "") + r.str();
    if (row.actors == 2 || headline_actors == 0) {  // the headline: N = 2, else the first N measured
      headline_actors = row.actors;
      json = JsonLine();
      json.Add("bench", "system")
          .Add("actors", row.actors)
          .Add("episodes", o.episodes)
          .Add("repeats", o.repeats)
          .Add("env_steps_per_s", dds_steps)
          .Add("updates_per_s", median(row.dds, &RunResult::updates_per_s))
          .Add("weights_latency_ms_p50", p50)
          .Add("weights_latency_ms_p99", p99)
          .Add("transport_overhead", overhead)
          .Add("transitions_lost", lost);
    }
  }
  results += "]";
  json.Raw("by_actors", results);
  const bench::CpuInfo cpu = bench::ReadCpuInfo();
  json.Add("cpu_model", cpu.model).Add("cpu_isa", cpu.cpu_isa).Add("build_isa", cpu.build_isa)
      .Add("cpu_cores", int64_t(cpu.cores));
  fmt::print("CPU: {} ({} cores, {}; this build: {})\n", cpu.model, cpu.cores, cpu.cpu_isa, cpu.build_isa);
  std::filesystem::remove_all(dir);
  json.Print();
  return Status::Ok();
}

}  // namespace
}  // namespace rqf

int main(int argc, char** argv) {
  CLI::App app{"rqf-bench-system: end-to-end throughput and weights latency, DDS processes against in-process"};
  app.option_defaults()->always_capture_default();  // --help shows every option's default
  rqf::Options o;
  app.add_option("--actors", o.actors, "Train actor counts to measure")->capture_default_str();
  app.add_option("--repeats", o.repeats, "Runs per actor count and mode (the median is reported)")
      ->check(CLI::Range(1, 100))
      ->capture_default_str();
  app.add_option("--episodes", o.episodes, "Training episodes per run")->check(CLI::Range(50, 1000000))->capture_default_str();
  app.add_option("--update-threads", o.update_threads, "The learner's update threads")->capture_default_str();
  app.add_option("--config", o.config, "The config (its networks and schedule; evaluation is turned off)")
      ->capture_default_str();
  app.add_option("--work-dir", o.work_dir, "Where the runs' directories go (removed afterwards)");
  app.add_option("--blas-kernel", o.blas_kernel,
                 "OpenBLAS kernel of every process: auto (detect the CPU, ignoring OPENBLAS_CORETYPE), inherit, or a "
                 "core name")
      ->capture_default_str();
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  rqf::ReexecForBlasKernel(o.blas_kernel, "rqf-bench-system", argv);
  spdlog::set_pattern("[%H:%M:%S.%e] [%l] %v");
  const rqf::Status status = rqf::Run(o);
  if (!status.ok()) {
    spdlog::error("rqf-bench-system: {}", status.ToString());
    return rqf::ExitCodeFor(status);
  }
  return 0;
}
