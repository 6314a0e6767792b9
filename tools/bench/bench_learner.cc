// rqf-bench-learner: the time of one full learner update of the paper's shape, RQF and IQF, beside the
// same update written in PyTorch (tools/bench/run_torch_reference.sh), measured in the same run; and RQF with
// BF16 matrix products (learner.matmul_precision, where the CPU has AVX512_BF16) in turns with FP32.
//
// Shape: 4 agents, observation 42, MLP 3 x 256 tanh, 6 coefficients (polynomial order 2, 2-d
// actions), batch 512, 1000 random target actions. Prints a table and, as its last line, one JSON
// object.
#include <algorithm>
#include <array>
#include <chrono>
#include <cstdio>
#include <memory>
#include <regex>
#include <optional>
#include <string>
#include <vector>

#include <CLI/CLI.hpp>
#include <fmt/format.h>

#include <time.h>
#include <unistd.h>

#include <cmath>
#include <cstdlib>

#include "common/blas_threads.h"
#include "common/learning/td_update.h"
#include "common/process/command_line.h"
#include "tools/bench/blas_kernel.h"
#include "tools/bench/cpu_info.h"
#include "tools/bench/median.h"
#include "tools/bench/flop_peak.h"

namespace rqf {
namespace {

struct Options {
  int agents = 4;
  int observation_dim = 42;
  int hidden = 256;
  int layers = 3;
  int batch = 512;
  int samples = 1000;
  int threads = 0;  // 0: every hardware thread
  int warmup = 5;
  int updates = 20;
  int repeats = 5;
  bool torch = true;
  bool bf16 = true;
  std::string blas_kernel = "auto";
  std::string torch_script = std::string(RQF_SOURCE_DIR) + "/tools/bench/run_torch_reference.sh";
};

using bench::Median;

// FLOPs of one update, counted as 2 per multiply-add of the matrix products (elementwise work is not
// counted): per agent, the prediction's forward, its backward (weight gradients of every layer, input
// gradients of all but the first), the target's forward on s', and the (M x K) x (K x B) candidate
// values. For the paper's shape this is the PyTorch reference's count too (2.33e9).
double UpdateFlops(const Options& o, const MlpSpec& spec, int num_coefficients) {
  const double macs = double(spec.forward_macs());
  const double first_layer = double(spec.layer_input(0)) * spec.layer_output(0);
  const double forward = macs, weight_gradients = macs, input_gradients = macs - first_layer, target = macs;
  const double per_agent = 2.0 * o.batch * (forward + weight_gradients + input_gradients + target) +
                           2.0 * o.samples * num_coefficients * o.batch;
  return o.agents * per_agent;
}

struct Timing {
  double median_ms = 0, min_ms = 0, max_ms = 0;
  // The process's CPU time per update, all threads (median): unlike the wall time, not lengthened by other
  // processes taking the cores, so the steadier figure on a shared machine (with more than one thread it also
  // counts the pool's waits).
  double cpu_median_ms = 0;
};

double ProcessCpuMs() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec * 1e3 + t.tv_nsec * 1e-6;
}

// One learner update of the benchmark's shape, ready to be stepped: a team, a random batch and an updater.
// target: the bootstrap rule (kTwinMin also steps the second networks).
class UpdateRun {
 public:
  UpdateRun(const Options& o, UpdateRule rule, const QFunctionalSpec& spec, ThreadPool& pool,
            BootstrapTarget target = BootstrapTarget::kMax, MatmulPrecision precision = MatmulPrecision::kFp32)
      : rule_(rule),
        rng_(7),
        team_(MakeTeam<float>(o.agents, spec, AdamOptions{}, rng_)),
        twin_(MakeTeam<float>(target == BootstrapTarget::kTwinMin ? o.agents : 0, spec, AdamOptions{}, Rng(8))),
        updater_(MakeOptions(o, target, precision), &pool),
        graph_(RelationalGraph::PaperBefore(o.agents)) {
    batch_.Resize(o.agents, o.observation_dim, 2, o.batch);
    for (int j = 0; j < o.agents; ++j) {
      batch_.observations[j].setRandom();
      batch_.next_observations[j].setRandom();
      batch_.actions[j].setRandom();
    }
    batch_.rewards.setRandom();
    for (int b = 0; b < o.batch; ++b) batch_.terminals[b] = (b % 50 == 0) ? 1.f : 0.f;
  }

  void Step() {
    std::vector<AgentNetworks<float>>* twin = twin_.empty() ? nullptr : &twin_;
    if (rule_ == UpdateRule::kRelational) {
      updater_.RelationalUpdate(team_, batch_, graph_, rng_, twin);
    } else {
      updater_.IndependentUpdate(team_, batch_, rng_, twin);
    }
  }

 private:
  static UpdateOptions MakeOptions(const Options& o, BootstrapTarget target, MatmulPrecision precision) {
    UpdateOptions options;
    options.maximizer.num_samples = o.samples;
    options.target = target;
    options.matmul_precision = precision;
    return options;
  }

  UpdateRule rule_;
  Rng rng_;
  std::vector<AgentNetworks<float>> team_, twin_;
  JointBatch<float> batch_;
  TdUpdater<float> updater_;
  RelationalGraph graph_;
};

// The median, min and max ms per update of each run over o.repeats repeats of o.updates updates, after
// o.warmup untimed ones. The runs take turns within each repeat, so that a load that comes and goes on a
// shared machine falls on all of them alike.
std::vector<Timing> TimeInTurns(const Options& o, const std::vector<UpdateRun*>& runs) {
  using Clock = std::chrono::steady_clock;
  for (UpdateRun* run : runs) {
    for (int i = 0; i < o.warmup; ++i) run->Step();
  }
  std::vector<std::vector<double>> per_update_ms(runs.size()), cpu_per_update_ms(runs.size());
  for (int r = 0; r < o.repeats; ++r) {
    for (size_t k = 0; k < runs.size(); ++k) {
      const auto t0 = Clock::now();
      const double cpu0 = ProcessCpuMs();
      for (int i = 0; i < o.updates; ++i) runs[k]->Step();
      cpu_per_update_ms[k].push_back((ProcessCpuMs() - cpu0) / o.updates);
      per_update_ms[k].push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count() / o.updates);
    }
  }
  std::vector<Timing> timings;
  for (size_t k = 0; k < runs.size(); ++k) {
    const auto& ms = per_update_ms[k];
    timings.push_back({Median(ms), *std::min_element(ms.begin(), ms.end()), *std::max_element(ms.begin(), ms.end()),
                       Median(cpu_per_update_ms[k])});
  }
  return timings;
}

Timing TimeUpdates(const Options& o, UpdateRule rule, const QFunctionalSpec& spec, ThreadPool& pool,
                   BootstrapTarget target = BootstrapTarget::kMax) {
  UpdateRun run(o, rule, spec, pool, target);
  return TimeInTurns(o, {&run})[0];
}

// Runs the PyTorch reference; returns its last output line (a JSON object) or "" if it failed.
std::string RunTorchReference(const Options& o, const std::string& coretype) {
  std::string command = fmt::format("bash '{}' --updates {} --algo both", o.torch_script, o.updates * 2);
  if (!coretype.empty()) command += " --coretype " + coretype;
  command += " 2>&1";
  std::unique_ptr<FILE, int (*)(FILE*)> pipe(popen(command.c_str(), "r"), pclose);
  if (!pipe) return "";
  std::string output;
  std::array<char, 4096> buffer;
  while (fgets(buffer.data(), buffer.size(), pipe.get())) output += buffer.data();
  const int status = pclose(pipe.release());
  std::string last;
  for (size_t begin = 0; begin < output.size();) {
    size_t end = output.find('\n', begin);
    if (end == std::string::npos) end = output.size();
    std::string line = output.substr(begin, end - begin);
    if (!line.empty()) last = line;
    begin = end + 1;
  }
  if (status != 0 || last.empty() || last.front() != '{') {
    fmt::print(stderr, "torch reference failed (status {}):\n{}\n", status, output);
    return "";
  }
  return last;
}

// The value of "key" in a flat JSON object: a number or a string, without the quotes.
std::string JsonField(const std::string& json, const std::string& key) {
  const std::regex pattern("\"" + key + "\"\\s*:\\s*(\"([^\"]*)\"|[-+0-9.eE]+)");
  std::smatch m;
  if (!std::regex_search(json, m, pattern)) return "";
  return m[2].matched ? m[2].str() : m[1].str();
}

// Largest error of a (256 x 256) x (256 x 128) product through Eigen (and so the BLAS) against the same
// product summed in double precision, relative to the inputs' scale.
double ProductError() {
  const MatrixXf w = MatrixXf::Random(256, 256), a = MatrixXf::Random(256, 128);
  MatrixXf z(256, 128);
  z.noalias() = w * a;
  double worst = 0.0;
  for (int j = 0; j < 128; ++j) {
    for (int i = 0; i < 256; ++i) {
      double sum = 0.0, scale = 0.0;
      for (int k = 0; k < 256; ++k) {
        sum += double(w(i, k)) * a(k, j);
        scale += std::abs(double(w(i, k)) * a(k, j));
      }
      worst = std::max(worst, std::abs(sum - z(i, j)) / std::max(scale, 1e-30));
    }
  }
  return worst;
}

int Main(int argc, char** argv) {
  Options o;
  CLI::App app{"rqf-bench-learner: ms per RQF and IQF update of the paper's shape, against PyTorch"};
  app.option_defaults()->always_capture_default();  // --help shows every option's default
  app.add_option("--agents", o.agents, "number of agents")->check(CLI::PositiveNumber);
  app.add_option("--batch", o.batch, "batch size")->check(CLI::PositiveNumber);
  app.add_option("--hidden", o.hidden, "hidden layer width")->check(CLI::PositiveNumber);
  app.add_option("--samples", o.samples, "random target actions per state")->check(CLI::PositiveNumber);
  app.add_option("--threads", o.threads, "threads for the update (0: all hardware threads)")->check(CLI::NonNegativeNumber);
  app.add_option("--updates", o.updates, "updates per timed repeat")->check(CLI::PositiveNumber);
  app.add_option("--repeats", o.repeats, "timed repeats (the median is reported)")->check(CLI::PositiveNumber);
  app.add_option("--warmup", o.warmup, "untimed updates first")->check(CLI::NonNegativeNumber);
  app.add_flag("!--no-torch", o.torch, "skip the PyTorch reference");
  app.add_flag("!--no-bf16", o.bf16, "skip the RQF update with BF16 matrix products");
  app.add_option("--torch-script", o.torch_script, "the PyTorch reference's wrapper script");
  app.add_option("--blas-kernel", o.blas_kernel,
                 "OpenBLAS kernel: auto (detect the CPU, ignoring OPENBLAS_CORETYPE), inherit (the environment's), "
                 "or a core name such as Cooperlake; the PyTorch reference gets the same kernel");
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;

  ReexecForBlasKernel(o.blas_kernel, "rqf-bench-learner", argv);
  UseSingleThreadedBlas();
  const std::string blas = BlasDescription();
  const double product_error = ProductError();
  if (product_error > 1e-5) {
    fmt::print(stderr, "rqf-bench-learner: the BLAS ({}) multiplies wrongly here (relative error {:.2g}); rerun with "
               "--blas-kernel inherit or another kernel\n", blas, product_error);
    return 1;
  }

  QFunctionalSpec spec;
  spec.observation_dim = o.observation_dim;
  spec.hidden_sizes.assign(o.layers, o.hidden);
  ThreadPool pool(o.threads);
  const int threads = pool.num_threads();
  const double flops = UpdateFlops(o, spec.network_spec(), BasisSize(spec.basis.order, spec.basis.action_dim));

  fmt::print("rqf-bench-learner: {} agents, obs {}, {} x {} tanh, K = 6, batch {}, {} target actions, {} thread(s)\n",
             o.agents, o.observation_dim, o.layers, o.hidden, o.batch, o.samples, threads);
  fmt::print("matrix products: {} (relative error {:.1g} against double precision)\n", blas, product_error);
  const double peak = bench::MeasureFmaPeakGflops(threads);
  // RQF in FP32 and, where the CPU has AVX512_BF16, with BF16 matrix products (learner.matmul_precision),
  // taking turns in one loop: their ratio is the figure to compare, the machine's load falls on both.
  const std::string bf16_unsupported = o.bf16 ? Bf16MatmulUnsupportedReason() : "skipped (--no-bf16)";
  Timing rqf, rqf_bf16;
  double bf16_peak = 0;
  {
    UpdateRun fp32_run(o, UpdateRule::kRelational, spec, pool);
    if (bf16_unsupported.empty()) {
      bf16_peak = bench::MeasureBf16DotPeakGflops(threads);
      UpdateRun bf16_run(o, UpdateRule::kRelational, spec, pool, BootstrapTarget::kMax, MatmulPrecision::kBf16);
      const std::vector<Timing> both = TimeInTurns(o, {&fp32_run, &bf16_run});
      rqf = both[0];
      rqf_bf16 = both[1];
    } else {
      rqf = TimeInTurns(o, {&fp32_run})[0];
    }
  }
  const Timing iqf = TimeUpdates(o, UpdateRule::kIndependent, spec, pool);
  // The stabilisers that add work: the double-Q target (one more forward pass at s') and the twin networks.
  const Timing rqf_double = TimeUpdates(o, UpdateRule::kRelational, spec, pool, BootstrapTarget::kDouble);
  const Timing rqf_twin = TimeUpdates(o, UpdateRule::kRelational, spec, pool, BootstrapTarget::kTwinMin);
  const double gflops = flops / (rqf.median_ms * 1e-3) * 1e-9;

  std::string torch_json;
  double torch_rqf = 0, torch_iqf = 0;
  if (o.torch) {
    std::string coretype;
#ifdef RQF_HAVE_OPENBLAS
    coretype = blas.substr(blas.rfind(' ') + 1);  // the kernel name ends BlasDescription()
#endif
    torch_json = RunTorchReference(o, coretype);
    if (!torch_json.empty()) {
      torch_rqf = std::stod(JsonField(torch_json, "torch_rqf_ms_per_update"));
      torch_iqf = std::stod(JsonField(torch_json, "torch_iqf_ms_per_update"));
    }
  }

  fmt::print("\n{:<28} {:>10} {:>10} {:>10}\n", "update", "median ms", "min ms", "max ms");
  fmt::print("{:<28} {:>10.2f} {:>10.2f} {:>10.2f}\n", "rqf (C++, Eigen)", rqf.median_ms, rqf.min_ms, rqf.max_ms);
  if (rqf_bf16.median_ms > 0) {
    fmt::print("{:<28} {:>10.2f} {:>10.2f} {:>10.2f}\n", "rqf, BF16 matmuls (oneDNN)", rqf_bf16.median_ms,
               rqf_bf16.min_ms, rqf_bf16.max_ms);
  }
  fmt::print("{:<28} {:>10.2f} {:>10.2f} {:>10.2f}\n", "iqf (C++, Eigen)", iqf.median_ms, iqf.min_ms, iqf.max_ms);
  fmt::print("{:<28} {:>10.2f} {:>10.2f} {:>10.2f}\n", "rqf, target DOUBLE", rqf_double.median_ms,
             rqf_double.min_ms, rqf_double.max_ms);
  fmt::print("{:<28} {:>10.2f} {:>10.2f} {:>10.2f}\n", "rqf, target TWIN_MIN", rqf_twin.median_ms, rqf_twin.min_ms,
             rqf_twin.max_ms);
  if (torch_rqf > 0) {
    fmt::print("{:<28} {:>10.2f}\n", "rqf (PyTorch reference)", torch_rqf);
    fmt::print("{:<28} {:>10.2f}\n", "iqf (PyTorch reference)", torch_iqf);
    fmt::print("PyTorch configuration: torch {}, BLAS {}, OPENBLAS_CORETYPE {}, {} thread(s), {}\n",
               JsonField(torch_json, "torch_version"), JsonField(torch_json, "blas"),
               JsonField(torch_json, "openblas_coretype"), JsonField(torch_json, "threads"),
               JsonField(torch_json, "formulation"));
  }
  fmt::print("FLOP per RQF update {:.3g}; achieved {:.1f} GFLOP/s; FMA peak of {} thread(s) {:.1f} GFLOP/s ({:.0f}%)\n",
             flops, gflops, threads, peak, 100.0 * gflops / peak);
  const double bf16_gflops = rqf_bf16.median_ms > 0 ? flops / (rqf_bf16.median_ms * 1e-3) * 1e-9 : 0;
  if (rqf_bf16.median_ms > 0) {
    fmt::print("BF16 matmuls: {:.2f} ms vs FP32 {:.2f} ms per RQF update, ratio {:.3f} (medians, in turns); achieved "
               "{:.1f} GFLOP/s; bf16 dot-product peak of {} thread(s) {:.1f} GFLOP/s ({:.0f}%)\n",
               rqf_bf16.median_ms, rqf.median_ms, rqf_bf16.median_ms / rqf.median_ms, bf16_gflops, threads, bf16_peak,
               100.0 * bf16_gflops / bf16_peak);
    fmt::print("BF16 matmuls, CPU time per update (all threads): {:.2f} ms vs FP32 {:.2f} ms, ratio {:.3f}\n",
               rqf_bf16.cpu_median_ms, rqf.cpu_median_ms, rqf_bf16.cpu_median_ms / rqf.cpu_median_ms);
  } else {
    fmt::print("BF16 matmuls: not timed: {}\n", bf16_unsupported);
  }

  std::string json = fmt::format(
      "{{\"rqf_ms_per_update\": {:.3f}, \"iqf_ms_per_update\": {:.3f}, \"gflops_achieved\": {:.1f}, "
      "\"peak_gflops\": {:.1f}, \"fraction_of_peak\": {:.3f}, \"flops_per_update\": {:.4g}, \"threads\": {}, "
      "\"batch\": {}, \"agents\": {}, \"target_samples\": {}, \"blas\": \"{}\"",
      rqf.median_ms, iqf.median_ms, gflops, peak, gflops / peak, flops, threads, o.batch, o.agents, o.samples, blas);
  json += fmt::format(", \"rqf_double_ms_per_update\": {:.3f}, \"rqf_twin_min_ms_per_update\": {:.3f}",
                      rqf_double.median_ms, rqf_twin.median_ms);
  if (rqf_bf16.median_ms > 0) {
    json += fmt::format(
        ", \"rqf_bf16_ms_per_update\": {:.3f}, \"bf16_over_fp32\": {:.3f}, \"bf16_gflops_achieved\": {:.1f}, "
        "\"bf16_peak_gflops\": {:.1f}, \"bf16_fraction_of_peak\": {:.3f}, \"rqf_cpu_ms_per_update\": {:.3f}, "
        "\"rqf_bf16_cpu_ms_per_update\": {:.3f}, \"bf16_over_fp32_cpu\": {:.3f}",
        rqf_bf16.median_ms, rqf_bf16.median_ms / rqf.median_ms, bf16_gflops, bf16_peak, bf16_gflops / bf16_peak,
        rqf.cpu_median_ms, rqf_bf16.cpu_median_ms, rqf_bf16.cpu_median_ms / rqf.cpu_median_ms);
  } else {
    json += ", \"rqf_bf16_ms_per_update\": null";
  }
  if (torch_rqf > 0) {
    json += fmt::format(
        ", \"torch_ms_per_update\": {:.3f}, \"torch_iqf_ms_per_update\": {:.3f}, \"speedup_vs_torch\": {:.2f}, "
        "\"iqf_speedup_vs_torch\": {:.2f}, \"torch_config\": \"{} {} {} threads={}\"",
        torch_rqf, torch_iqf, torch_rqf / rqf.median_ms, torch_iqf / iqf.median_ms, JsonField(torch_json, "blas"),
        JsonField(torch_json, "openblas_coretype"), JsonField(torch_json, "formulation"),
        JsonField(torch_json, "threads"));
  }
  const bench::CpuInfo cpu = bench::ReadCpuInfo();
  json += ", " + bench::CpuJsonFields(cpu) + "}";
  fmt::print("CPU: {} ({} cores, {}; this build: {})\n", cpu.model, cpu.cores, cpu.cpu_isa, cpu.build_isa);
  fmt::print("{}\n", json);
  return 0;
}

}  // namespace
}  // namespace rqf

int main(int argc, char** argv) { return rqf::Main(argc, argv); }
