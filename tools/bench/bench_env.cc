// rqf-bench-env: how fast one thread steps the multi-agent Ant, against the physics alone.
//
//   (c) raw physics bound: frame_skip x mj_step on the same model and a bare mjData, random ctrl, a noisy
//       reset every episode length, nothing else. An env step can only approach it.
//   (a) AntEnv::Step with uniform-random actions (sanitising, malfunction dispatch, mj_rnePostConstraint,
//       observations, reward, episode bookkeeping included).
//   (b) the same with the paper's policy for all four agents: each agent's Q-functional (42 -> 256 -> 256 ->
//       256 -> 6, tanh, float32) on its own observation, then the greedy action, either by random search over
//       1000 uniform actions (one candidate set per call, shared by all columns, as the action maximizer
//       draws one set per call) or by the exact argmax of the quadratic. Run over K environments per thread
//       (VectorEnv, one batched network pass per agent for all K) and over K = 1.
// Also: the mean return of the uniform-random policy over --episodes episodes, with a 95% CI.
// Each rate is the median of --repeats timed runs (all workloads interleaved round-robin), in env steps per
// CPU-second of the bench's thread (and, for reference, per wall-clock second, which other processes on the
// same cores slow down). Prints a table, then one JSON object as the last line.
#include <fmt/core.h>
#include <mujoco/mujoco.h>
#include <spdlog/spdlog.h>
#include <CLI/CLI.hpp>

#include <time.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "actor/acting_policy.h"
#include "actor/ant_env.h"
#include "actor/ant_model.h"
#include "actor/vector_env.h"
#include "common/learning/action_maximizer.h"
#include "common/learning/q_functional.h"
#include "common/rng.h"
#include "tools/bench/cpu_info.h"
#include "tools/bench/median.h"

namespace rqf {
namespace {

struct Options {
  int steps = 20000;   // env steps per timed run
  int repeats = 5;     // timed runs per measurement; the median is reported
  int episodes = 200;  // episodes of the random-policy return estimate
  int envs = 16;       // K, environments per thread for the batched policy
  std::uint64_t seed = 1;
  std::string model_path;
};

// Env steps per second of one thread, by two clocks: the thread's CPU time (steps per core-second, what
// "per core" means, and robust to other processes sharing the cores) and the wall clock.
struct Rate {
  double median = 0, min = 0, max = 0;  // per CPU-second of this thread
  double wall_median = 0;               // per wall-clock second
};

double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

using bench::Median;

// A timed workload: run(calls) performs calls x units_per_call env steps (or joint actions).
struct Workload {
  Workload(std::string n, int units, std::function<void(int)> r)
      : name(std::move(n)), units_per_call(units), run(std::move(r)) {}

  std::string name;
  int units_per_call = 1;
  std::function<void(int)> run;
  std::vector<double> cpu_rates, wall_rates;  // units per second, one per repeat

  Rate rate() const {
    return Rate{Median(cpu_rates), *std::min_element(cpu_rates.begin(), cpu_rates.end()),
                *std::max_element(cpu_rates.begin(), cpu_rates.end()), Median(wall_rates)};
  }
};

// Warms every workload up once, then times them round-robin `repeats` times, so that a change of load on
// the machine touches all of them alike rather than whichever ran at that moment.
void RunRoundRobin(const Options& o, std::vector<Workload>& workloads) {
  for (Workload& w : workloads) w.run(std::max(1, o.steps / 10 / w.units_per_call));
  for (int r = 0; r < o.repeats; ++r) {
    for (Workload& w : workloads) {
      const int calls = std::max(1, o.steps / w.units_per_call);
      const auto wall0 = std::chrono::steady_clock::now();
      const double cpu0 = ThreadCpuSeconds();
      w.run(calls);
      const double cpu = ThreadCpuSeconds() - cpu0;
      const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
      const double units = static_cast<double>(calls) * w.units_per_call;
      w.cpu_rates.push_back(units / cpu);
      w.wall_rates.push_back(units / wall);
    }
  }
}

JointAction UniformAction(Rng& rng) {
  JointAction a;
  for (auto& agent : a) {
    for (float& v : agent) v = static_cast<float>(rng.Uniform(-1.0, 1.0));
  }
  return a;
}

// The four agents' greedy policy over K environments: the actor's ActingPolicy::Greedy, which runs each
// agent's network once on its K observations (batch K: the weights are read once for all K) and then one
// maximisation over all 4K coefficient columns (random search: one candidate set of 1000 actions per call).
class GreedyPolicy {
 public:
  static QFunctionalSpec Spec() {
    QFunctionalSpec spec;
    spec.observation_dim = kObsDim;
    return spec;
  }

  GreedyPolicy(MaximizerMethod method, int num_envs, std::uint64_t seed)
      : rng_(seed), acting_(kNumAgents, Spec(), MaximizerSpec{method, 1000}) {
    for (int agent = 0; agent < kNumAgents; ++agent) {
      Rng init = rng_.Derive(agent);
      acting_.agent(agent).network().Initialize(init);
    }
    observations_.resize(kObsDim, kNumAgents * num_envs);
  }

  // observations: (K) joint observations; writes (K) joint actions.
  void Act(const std::vector<JointObservation>& observations, std::vector<JointAction>* actions) {
    const int k_envs = static_cast<int>(observations.size());
    for (int k = 0; k < k_envs; ++k) {
      for (int agent = 0; agent < kNumAgents; ++agent) {
        std::copy(observations[k][agent].begin(), observations[k][agent].end(),
                  observations_.col(k * kNumAgents + agent).data());
      }
    }
    acting_.Greedy(observations_, rng_, &best_actions_);
    actions->resize(k_envs);
    for (int k = 0; k < k_envs; ++k) {
      for (int agent = 0; agent < kNumAgents; ++agent) {
        for (int j = 0; j < kActionDim; ++j) (*actions)[k][agent][j] = best_actions_(j, k * kNumAgents + agent);
      }
    }
  }

 private:
  Rng rng_;
  ActingPolicy acting_;    // the four agents' Q-functionals
  MatrixXf observations_;  // (obs_dim x 4K), column k * 4 + agent
  MatrixXf best_actions_;  // (action_dim x 4K), same layout
};

struct ReturnEstimate {
  double mean = 0, ci95 = 0, flip_fraction = 0;
};

ReturnEstimate RandomPolicyReturn(AntEnv& env, int episodes, Rng& rng) {
  std::vector<double> returns;
  int flips = 0;
  for (int e = 0; e < episodes; ++e) {
    env.Reset();
    double g = 0;
    StepResult r;
    while (!r.done()) {
      r = env.Step(UniformAction(rng));
      g += r.reward.total;
    }
    flips += r.terminal ? 1 : 0;
    returns.push_back(g);
  }
  double mean = 0;
  for (double g : returns) mean += g;
  mean /= episodes;
  double var = 0;
  for (double g : returns) var += (g - mean) * (g - mean);
  var = episodes > 1 ? var / (episodes - 1) : 0.0;
  return {mean, 1.96 * std::sqrt(var / episodes), static_cast<double>(flips) / episodes};
}

int Main(int argc, char** argv) {
  Options o;
  CLI::App app{"rqf-bench-env: Ant 4x2 env steps/s on one thread vs the raw physics bound"};
  app.option_defaults()->always_capture_default();  // --help shows every option's default
  app.add_option("--steps", o.steps, "env steps per timed run")->check(CLI::PositiveNumber);
  app.add_option("--repeats", o.repeats, "timed runs per measurement (the median is reported)")
      ->check(CLI::PositiveNumber);
  app.add_option("--episodes", o.episodes, "episodes of the random-policy return (0 skips it)")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--envs", o.envs, "K: environments one thread steps with one batched policy pass")
      ->check(CLI::PositiveNumber);
  app.add_option("--seed", o.seed, "seed of actions, resets and networks");
  app.add_option("--model", o.model_path, "Ant MJCF (default: $RQF_ASSET_DIR/ant.xml or the source tree's)");
  CLI11_PARSE(app, argc, argv);
  spdlog::set_level(spdlog::level::warn);

  auto ant = AntModel::Load(o.model_path);
  const mjModel* m = ant->model();
  const AntEnvConfig config{.seed = o.seed};

  std::vector<Workload> workloads;

  // (c) raw physics bound.
  mjData* raw = mj_makeData(m);
  Rng raw_rng(o.seed);
  int raw_step_in_episode = 0;
  auto raw_reset = [&] {
    mj_resetData(m, raw);
    for (int i = 0; i < m->nq; ++i) raw->qpos[i] = m->qpos0[i] + raw_rng.Uniform(-0.1, 0.1);
    for (int i = 0; i < m->nv; ++i) raw->qvel[i] = 0.1 * raw_rng.Normal();
    mj_forward(m, raw);
    raw_step_in_episode = 0;
  };
  raw_reset();
  workloads.emplace_back("(c) raw physics bound (5 x mj_step)", 1, [&](int steps) {
    for (int t = 0; t < steps; ++t) {
      for (int u = 0; u < m->nu; ++u) raw->ctrl[u] = raw_rng.Uniform(-1.0, 1.0);
      for (int s = 0; s < config.frame_skip; ++s) mj_step(m, raw);
      if (++raw_step_in_episode == config.max_episode_steps) raw_reset();
    }
  });

  // (a) random actions through the environment.
  AntEnv env(ant, config);
  Rng action_rng(o.seed + 1);
  env.Reset();
  workloads.emplace_back("(a) env, uniform-random actions", 1, [&](int steps) {
    for (int t = 0; t < steps; ++t) {
      if (env.Step(UniformAction(action_rng)).done()) env.Reset();
    }
  });

  // (b) the Q-functional policy, over K environments stepped in turn by this thread (K = --envs and K = 1).
  // One call = one policy pass + one StepAll = K env steps.
  struct PolicyRig {
    GreedyPolicy policy;
    VectorEnv envs;
    std::vector<JointObservation> obs;
    std::vector<JointAction> actions;
  };
  std::vector<std::unique_ptr<PolicyRig>> rigs;
  auto add_policy = [&](const std::string& name, MaximizerMethod method, int num_envs) {
    rigs.push_back(std::make_unique<PolicyRig>(
        PolicyRig{GreedyPolicy(method, num_envs, o.seed + 2), VectorEnv(ant, config, num_envs), {}, {}}));
    PolicyRig* rig = rigs.back().get();
    rig->obs = rig->envs.ResetAll();
    workloads.emplace_back(name, num_envs, [rig](int calls) {
      for (int t = 0; t < calls; ++t) {
        rig->policy.Act(rig->obs, &rig->actions);
        rig->obs = rig->envs.StepAll(rig->actions).observations;
      }
    });
  };
  const std::string k = std::to_string(o.envs);
  add_policy("(b) policy, 1000 samples, K=" + k + " envs", MaximizerMethod::kRandomSearch, o.envs);
  add_policy("(b) policy, exact argmax, K=" + k + " envs", MaximizerMethod::kExactQuadratic, o.envs);
  add_policy("(b) policy, 1000 samples, K=1 env", MaximizerMethod::kRandomSearch, 1);
  add_policy("(b) policy, exact argmax, K=1 env", MaximizerMethod::kExactQuadratic, 1);

  // The policy alone (no physics), joint actions per second on a fixed observation.
  std::vector<std::unique_ptr<GreedyPolicy>> bare;
  const std::vector<JointObservation> fixed_obs(o.envs, env.observations());
  std::vector<JointAction> bare_actions;
  auto add_bare = [&](const std::string& name, MaximizerMethod method, int num_envs) {
    bare.push_back(std::make_unique<GreedyPolicy>(method, num_envs, o.seed + 3));
    GreedyPolicy* policy = bare.back().get();
    workloads.emplace_back(name, num_envs, [policy, num_envs, &fixed_obs, &bare_actions](int calls) {
      const std::vector<JointObservation> obs(fixed_obs.begin(), fixed_obs.begin() + num_envs);
      for (int t = 0; t < calls; ++t) policy->Act(obs, &bare_actions);
    });
  };
  add_bare("policy alone, 1000 samples, K=" + k, MaximizerMethod::kRandomSearch, o.envs);
  add_bare("policy alone, exact argmax, K=" + k, MaximizerMethod::kExactQuadratic, o.envs);
  add_bare("policy alone, 1000 samples, K=1", MaximizerMethod::kRandomSearch, 1);
  add_bare("policy alone, exact argmax, K=1", MaximizerMethod::kExactQuadratic, 1);

  RunRoundRobin(o, workloads);
  mj_deleteData(raw);
  const Rate raw_rate = workloads[0].rate();
  const Rate random_rate = workloads[1].rate();
  const Rate policy_search = workloads[2].rate();
  const Rate policy_exact = workloads[3].rate();
  const Rate policy_search_k1 = workloads[4].rate();
  const Rate policy_exact_k1 = workloads[5].rate();
  const double search_us = 1e6 / workloads[6].rate().median;
  const double exact_us = 1e6 / workloads[7].rate().median;
  const double search_us_k1 = 1e6 / workloads[8].rate().median;
  const double exact_us_k1 = 1e6 / workloads[9].rate().median;

  ReturnEstimate baseline;
  if (o.episodes > 0) {
    AntEnv eval(ant, AntEnvConfig{.seed = o.seed + 4});
    Rng eval_rng(o.seed + 5);
    baseline = RandomPolicyReturn(eval, o.episodes, eval_rng);
  }

  const char* integrator = m->opt.integrator == mjINT_RK4 ? "RK4" : "other";
  fmt::print("Ant 4x2, {} x {} s steps per env step ({}), one thread, {} env steps x {} runs (median)\n",
             config.frame_skip, m->opt.timestep, integrator, o.steps, o.repeats);
  fmt::print("{:<46} {:>10} {:>10} {:>10} {:>8} {:>10}\n", "env steps per CPU-second", "median", "min", "max",
             "vs raw", "wall med.");
  auto row = [&](const char* name, const Rate& r) {
    fmt::print("{:<46} {:>10.0f} {:>10.0f} {:>10.0f} {:>8.3f} {:>10.0f}\n", name, r.median, r.min, r.max,
               r.median / raw_rate.median, r.wall_median);
  };
  for (int w = 0; w < 6; ++w) row(workloads[w].name.c_str(), workloads[w].rate());
  fmt::print(
      "policy alone, us per joint action (4 agents): K={}: {:.1f} (1000 samples), {:.1f} (exact); "
      "K=1: {:.1f}, {:.1f}\n",
      o.envs, search_us, exact_us, search_us_k1, exact_us_k1);
  if (o.episodes > 0) {
    fmt::print(
        "uniform-random policy return: {:.2f} +- {:.2f} (95% CI, {} episodes), upside down in {:.1f}%\n",
        baseline.mean, baseline.ci95, o.episodes, 100.0 * baseline.flip_fraction);
  }
  const bench::CpuInfo cpu = bench::ReadCpuInfo();
  fmt::print("CPU: {} ({} cores, {}; this build: {})\n", cpu.model, cpu.cores, cpu.cpu_isa, cpu.build_isa);
  const double policy_vs_raw = policy_search.median / raw_rate.median;
  fmt::print(
      "{{\"bench\": \"env\", \"integrator\": \"{}\", \"frame_skip\": {}, \"steps_per_run\": {}, \"repeats\": "
      "{}, "
      "\"rate_clock\": \"thread_cpu_time\", \"raw_physics_steps_per_s_wall\": {:.0f}, "
      "\"env_steps_per_s_random_wall\": {:.0f}, \"env_steps_per_s_policy_wall\": {:.0f}, "
      "\"raw_physics_steps_per_s\": {:.0f}, \"env_steps_per_s_random\": {:.0f}, "
      "\"env_steps_per_s_policy\": {:.0f}, \"env_steps_per_s_policy_exact\": {:.0f}, "
      "\"policy_vs_raw\": {:.4f}, \"policy_exact_vs_raw\": {:.4f}, \"random_vs_raw\": {:.4f}, "
      "\"policy_us_per_joint_action\": {:.2f}, \"policy_exact_us_per_joint_action\": {:.2f}, "
      "\"policy_envs_per_thread\": {}, \"env_steps_per_s_policy_k1\": {:.0f}, "
      "\"env_steps_per_s_policy_exact_k1\": {:.0f}, \"policy_vs_raw_k1\": {:.4f}, "
      "\"policy_exact_vs_raw_k1\": {:.4f}, \"policy_us_per_joint_action_k1\": {:.2f}, "
      "\"policy_exact_us_per_joint_action_k1\": {:.2f}, "
      "\"target_policy_vs_raw_0_8_met\": {}, \"target_4000_steps_per_s_met\": {}, "
      "\"random_policy_episodes\": {}, \"random_policy_mean_return\": {:.3f}, \"random_policy_ci95\": "
      "{:.3f}, "
      "\"random_policy_flip_fraction\": {:.4f}, {}}}\n",
      integrator, config.frame_skip, o.steps, o.repeats, raw_rate.wall_median, random_rate.wall_median,
      policy_search.wall_median, raw_rate.median, random_rate.median, policy_search.median,
      policy_exact.median, policy_vs_raw, policy_exact.median / raw_rate.median,
      random_rate.median / raw_rate.median, search_us, exact_us, o.envs, policy_search_k1.median,
      policy_exact_k1.median, policy_search_k1.median / raw_rate.median,
      policy_exact_k1.median / raw_rate.median, search_us_k1, exact_us_k1,
      policy_vs_raw >= 0.8 ? "true" : "false", policy_search.median >= 4000 ? "true" : "false", o.episodes,
      baseline.mean, baseline.ci95, baseline.flip_fraction, bench::CpuJsonFields(cpu));
  return 0;
}

}  // namespace
}  // namespace rqf

int main(int argc, char** argv) { return rqf::Main(argc, argv); }
