// rqf-bench-replay: how long ReplayBuffer::Sample takes for one update's batch, against the replay's size.
//
// A scaled run's replay holds 83,000 joint transitions (~110 MB), the paper's 500,000 (~670 MB): far more than
// the caches, so every sampled transition's columns (4 agents x observation, action, next observation: ~31 cache
// lines) are misses. This fills replays of the paper's shapes (4 agents, 42 observation values, 2 actions; episodes
// of 100 steps from two interleaved actors, linked for n-step returns) with --capacities transitions each and times
// Sample(--batch, n = --n-step), the median over --rounds rounds of --samples calls. Prints a table, then one JSON
// object as the last line.
#include <fmt/core.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/process/command_line.h"
#include "common/rng.h"
#include "learner/replay_buffer.h"
#include "tools/bench/cpu_info.h"
#include "tools/bench/median.h"

namespace rqf {
namespace {

struct Options {
  std::vector<int64_t> capacities{10000, 83000, 500000};
  int batch = 512;     // learner.batch_size (the paper's)
  int n_step = 3;      // learner.n_step (the strong configs')
  int samples = 200;   // Sample calls per round
  int rounds = 7;
};

constexpr ReplayShape kPaperShape{/*num_agents=*/4, /*observation_dim=*/42, /*action_dim=*/2};
constexpr int kEpisodeSteps = 100;
constexpr int kActors = 2;

// A full replay of `capacity` transitions: kActors interleaved episodes of kEpisodeSteps steps, each step linked
// to its predecessor, every tenth episode ending in a flip. The values are random (their content does not matter
// to the cost, only that the storage is touched).
void Fill(ReplayBuffer& replay, Rng& rng) {
  std::vector<Matrix<float>> observations(16, Matrix<float>(kPaperShape.observation_dim, kPaperShape.num_agents));
  for (Matrix<float>& m : observations) {
    for (int i = 0; i < int(m.size()); ++i) m.data()[i] = float(rng.Uniform(-1, 1));
  }
  Matrix<float> actions(kPaperShape.action_dim, kPaperShape.num_agents);
  std::vector<int64_t> previous(kActors, -1);
  std::vector<int> step(kActors, 0), episode(kActors, 0);
  for (int64_t t = 0; t < replay.capacity(); ++t) {
    const int a = int(t % kActors);
    for (int i = 0; i < int(actions.size()); ++i) actions.data()[i] = float(rng.Uniform(-1, 1));
    const bool last = step[a] == kEpisodeSteps - 1;
    const bool flip = last && episode[a] % 10 == 9;
    previous[a] = replay.Insert(observations[size_t(t % 16)], actions, float(rng.Uniform(-1, 1)), flip,
                                observations[size_t((t + 1) % 16)], previous[a]);
    if (last) {
      previous[a] = -1;
      step[a] = 0;
      ++episode[a];
    } else {
      ++step[a];
    }
  }
}

using bench::Median;

struct Row {
  int64_t capacity = 0;
  double memory_mb = 0;
  double sample_ms = 0;  // per Sample call, wall clock, median over rounds
};

int Run(const Options& o) {
  const bench::CpuInfo cpu = bench::ReadCpuInfo();
  const NStepReturns returns{.n = o.n_step, .gamma = 0.99};
  std::vector<Row> rows;
  for (const int64_t capacity : o.capacities) {
    ReplayBuffer replay(capacity, kPaperShape);
    Rng fill_rng(1);
    Fill(replay, fill_rng);
    Rng rng(2);
    JointBatch<float> batch;
    replay.Sample(o.batch, rng, &batch, returns);  // sizes the batch outside the timing
    std::vector<double> ms;
    for (int round = 0; round < o.rounds; ++round) {
      const auto start = std::chrono::steady_clock::now();
      for (int s = 0; s < o.samples; ++s) replay.Sample(o.batch, rng, &batch, returns);
      ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count() /
                   o.samples);
    }
    rows.push_back({capacity, double(replay.memory_bytes()) / 1e6, Median(ms)});
  }

  fmt::print("rqf-bench-replay: ReplayBuffer::Sample of {} transitions, n = {}, shapes 4 x (42, 2); median of {} "
             "rounds of {} calls\nCPU: {} ({} cores, {})\n\n",
             o.batch, o.n_step, o.rounds, o.samples, cpu.model, cpu.cores, cpu.cpu_isa);
  fmt::print("| replay (transitions) | storage MB | ms per Sample | against the smallest replay |\n");
  fmt::print("|---|---|---|---|\n");
  for (const Row& r : rows) {
    fmt::print("| {} | {:.0f} | {:.3f} | {:.2f}x |\n", r.capacity, r.memory_mb, r.sample_ms,
               r.sample_ms / rows.front().sample_ms);
  }
  std::string json =
      fmt::format("{{\"bench\":\"replay\",\"batch\":{},\"n_step\":{},\"rows\":[", o.batch, o.n_step);
  for (size_t i = 0; i < rows.size(); ++i) {
    json += fmt::format("{}{{\"capacity\":{},\"memory_mb\":{:.1f},\"sample_ms\":{:.4f}}}", i ? "," : "",
                        rows[i].capacity, rows[i].memory_mb, rows[i].sample_ms);
  }
  json += "]," + bench::CpuJsonFields(cpu) + "}";
  fmt::print("\n{}\n", json);
  return 0;
}

}  // namespace
}  // namespace rqf

int main(int argc, char** argv) {
  rqf::Options o;
  CLI::App app{"rqf-bench-replay: ReplayBuffer::Sample's time per update against the replay's size (median of "
               "rounds; a table, then one JSON line)."};
  app.add_option("--capacities", o.capacities, "replay sizes to fill and sample from")->check(CLI::PositiveNumber);
  app.add_option("--batch", o.batch, "transitions per Sample (learner.batch_size)")->check(CLI::PositiveNumber);
  app.add_option("--n-step", o.n_step, "n-step returns (learner.n_step)")->check(CLI::PositiveNumber);
  app.add_option("--samples", o.samples, "Sample calls per round")->check(CLI::PositiveNumber);
  app.add_option("--rounds", o.rounds, "rounds; the median is reported")
      ->check(CLI::PositiveNumber);
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  return rqf::Run(o);
}
