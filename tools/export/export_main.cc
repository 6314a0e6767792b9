// rqf-export: a trained policy out of its checkpoint, for other runtimes and analysis scripts.
//
//   rqf-export --checkpoint FILE | --run-dir DIR  --out policy.onnx  [--agent K | --all]
//   rqf-export ... --out policy.npz                                  (every agent's layers as NumPy arrays)
//   rqf-export ... --probe-out probe.csv [--probe-steps 1000] [--seed 1]
//
// ONNX (tools/export/policy_onnx.h): one model per agent, observation -> basis coefficients, checked by
// onnx::checker before it is written; with --all, OUT gains ".agentK" before its extension (policy.agent0.onnx);
// an OUT without an extension gets the format's (policy -> policy.onnx).
// NPZ: agent<j>.layer<l>.weight [out, in] and agent<j>.layer<l>.bias [out] (float32, the nn.Linear layout),
// basis_exponents [K, action_dim] and term_scale [K]; numpy.load reads it. The probe (policy_probe.h) is the
// C++ policy's output on real observations of the run's environment, to check another runtime against.
// The format is --format's, else OUT's extension's (.npz -> NPZ, anything else ONNX); a --format that
// contradicts the extension is a usage error (tools/export/export_format.h).
//
// Exit codes: 0 written; 2 usage, or a checkpoint that cannot be read or does not fit its config; 1 a runtime
// failure (writing a file).
#include <CLI/CLI.hpp>
#include <fmt/core.h>
#include <spdlog/spdlog.h>

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "common/config/learning_specs.h"
#include "common/learning/basis.h"
#include "common/process/command_line.h"
#include "common/process/log_level_flag.h"
#include "common/process/logging.h"
#include "actor/ant_layout.h"
#include "learner/learner_checkpoint.h"
#include "tools/export/export_format.h"
#include "tools/export/npz_writer.h"
#include "tools/export/policy_onnx.h"
#include "tools/export/policy_probe.h"

namespace rqf {
namespace {

struct Flags {
  std::string checkpoint, run_dir, out, probe_out;
  ExportFormat format = ExportFormat::kOnnx;  // from --format and --out (ChooseExportFormat)
  int agent = -1;
  bool all = false;
  int64_t probe_steps = 1000;
  uint64_t seed = 1;
};

int ExitCode(const Status& status) { return status.code() == StatusCode::kInvalidArgument ? 2 : 1; }

// policy.onnx -> policy.agent2.onnx
std::filesystem::path AgentPath(const std::filesystem::path& out, int agent) {
  std::filesystem::path path = out;
  path.replace_filename(out.stem().string() + ".agent" + std::to_string(agent) + out.extension().string());
  return path;
}

Status WriteNpz(const checkpoint::Checkpoint& ckpt, const std::vector<int>& agents, const std::filesystem::path& out) {
  const QFunctionalSpec spec = QFunctionalSpecFromConfig(ckpt.config(), kObsDim, kActionDim);
  const MlpSpec net = spec.network_spec();
  NpzWriter npz;
  for (int j : agents) {
    const auto& p = ckpt.agents(j).prediction();
    if (p.size() != net.num_parameters()) {
      return InvalidArgumentError(fmt::format("agent {}'s weights do not fit the config's network", j));
    }
    const float* v = p.data();
    for (int l = 0; l < net.num_layers(); ++l) {
      const int in = net.layer_input(l), out_dim = net.layer_output(l);
      std::vector<float> weight(size_t(out_dim) * in);
      for (int r = 0; r < out_dim; ++r) {
        for (int c = 0; c < in; ++c) weight[size_t(r) * in + c] = v[r + int64_t(c) * out_dim];  // to row-major
      }
      v += int64_t(out_dim) * in;
      npz.AddFloat32(fmt::format("agent{}.layer{}.weight", j, l), {out_dim, in}, weight);
      npz.AddFloat32(fmt::format("agent{}.layer{}.bias", j, l), {out_dim}, std::vector<float>(v, v + out_dim));
      v += out_dim;
    }
  }
  const Basis<float> basis(spec.basis);
  std::vector<int64_t> exponents;
  for (const auto& k : basis.exponents()) exponents.insert(exponents.end(), k.begin(), k.end());
  npz.AddInt64("basis_exponents", {basis.size(), basis.action_dim()}, exponents);
  npz.AddFloat32("term_scale", {basis.size()},
                 std::vector<float>(basis.term_scale().data(), basis.term_scale().data() + basis.size()));
  npz.AddInt64("weights_version", {1}, {int64_t(ckpt.weights_version())});
  RQF_RETURN_IF_ERROR(npz.Commit(out));
  fmt::print("rqf-export: wrote {} ({} agents, {} x {} parameters)\n", out.string(), agents.size(),
             net.num_parameters(), agents.size());
  return Status::Ok();
}

Status Main(const Flags& flags) {
  std::filesystem::path path = flags.checkpoint;
  if (path.empty()) {
    auto latest = LatestCheckpoint(std::filesystem::path(flags.run_dir) / "checkpoints");
    if (!latest.ok()) return InvalidArgumentError("--run-dir " + flags.run_dir + ": " + latest.status().ToString());
    path = latest.value();
  }
  checkpoint::Checkpoint ckpt;
  if (Status s = ReadProtoFile(path, &ckpt); !s.ok()) return InvalidArgumentError(path.string() + ": " + s.ToString());
  std::vector<int> agents;
  if (flags.agent >= 0) {
    if (flags.agent >= ckpt.agents_size()) {
      return InvalidArgumentError(fmt::format("--agent {}: the checkpoint has agents 0..{}", flags.agent,
                                              ckpt.agents_size() - 1));
    }
    agents.push_back(flags.agent);
  } else {
    for (int j = 0; j < ckpt.agents_size(); ++j) agents.push_back(j);
  }
  spdlog::info("rqf-export: {} ({} updates, weights version {}, run '{}')", path.string(), ckpt.counters().updates(),
               ckpt.weights_version(), ckpt.run_id());
  if (!flags.out.empty()) {
    if (flags.format == ExportFormat::kNpz) {
      RQF_RETURN_IF_ERROR(WriteNpz(ckpt, agents, flags.out));
    } else {
      for (int j : agents) {
        RQF_ASSIGN_OR_RETURN(onnx::ModelProto model, PolicyModel(ckpt, j));
        const std::filesystem::path out = agents.size() == 1 && !flags.all ? std::filesystem::path(flags.out)
                                                                           : AgentPath(flags.out, j);
        RQF_RETURN_IF_ERROR(CheckAndWriteModel(model, out));
        fmt::print("rqf-export: wrote {} (agent {}, checked by onnx::checker, opset {})\n", out.string(), j,
                   kPolicyOnnxOpset);
      }
    }
  }
  if (!flags.probe_out.empty()) {
    ProbeOptions probe;
    probe.steps = flags.probe_steps;
    probe.seed = flags.seed;
    RQF_RETURN_IF_ERROR(WritePolicyProbe(ckpt, probe, flags.probe_out));
    fmt::print("rqf-export: wrote {} ({} env steps x {} agents)\n", flags.probe_out, probe.steps, ckpt.agents_size());
  }
  return Status::Ok();
}

}  // namespace
}  // namespace rqf

int main(int argc, char** argv) {
  CLI::App app{"rqf-export: writes a checkpoint's policy as ONNX (one model per agent: observation -> basis "
               "coefficients, checked by onnx::checker) or as NumPy arrays, and a probe of the C++ policy's outputs "
               "to check another runtime against"};
  rqf::Flags flags;
  std::string log_level = "info";
  auto* checkpoint = app.add_option("--checkpoint", flags.checkpoint, "A learner checkpoint (ckpt-*.binpb)");
  auto* run_dir = app.add_option("--run-dir", flags.run_dir, "A run directory: its newest checkpoint");
  checkpoint->excludes(run_dir);
  app.add_option("--out", flags.out, "The file to write: ONNX, or NumPy arrays when it ends in .npz");
  std::string format;
  app.add_option("--format", format, "onnx or npz (default: from --out's extension, .npz -> npz, else onnx)")
      ->check(CLI::IsMember({"onnx", "npz"}));
  auto* agent = app.add_option("--agent", flags.agent, "Only this agent")->check(CLI::Range(0, 63));
  auto* all = app.add_flag("--all", flags.all, "Every agent (the default): ONNX gets one file each, OUT.agentK.EXT");
  agent->excludes(all);
  app.add_option("--probe-out", flags.probe_out, "Also write the C++ policy's outputs on real observations (CSV)");
  app.add_option("--probe-steps", flags.probe_steps, "Env steps of the probe (rows: steps x agents)")
      ->check(CLI::Range(int64_t(1), int64_t(1000000)))
      ->capture_default_str();
  app.add_option("--seed", flags.seed, "Seed of the probe's environment and exploration")->capture_default_str();
  rqf::AddLogLevelFlag(app, &log_level);
  if (const std::optional<int> exit_code = rqf::ParseCommandLine(app, argc, argv)) return *exit_code;
  if (flags.checkpoint.empty() && flags.run_dir.empty()) {
    fmt::print(stderr, "rqf-export: give --checkpoint FILE or --run-dir DIR\n");
    return 2;
  }
  if (flags.out.empty() && flags.probe_out.empty()) {
    fmt::print(stderr, "rqf-export: nothing to write: give --out and/or --probe-out\n");
    return 2;
  }
  if (!flags.out.empty()) {
    const rqf::StatusOr<rqf::ExportFormat> chosen = rqf::ChooseExportFormat(format, flags.out);
    if (!chosen.ok()) {
      fmt::print(stderr, "rqf-export: {}\n", chosen.status().message());
      return 2;
    }
    flags.format = *chosen;
    flags.out = rqf::ExportPath(*chosen, flags.out).string();
  }
  rqf::SetUpProcessLogging("rqf-export", spdlog::level::from_str(log_level));
  const rqf::Status status = rqf::Main(flags);
  if (!status.ok()) {
    fmt::print(stderr, "rqf-export: {}\n", status.ToString());
    return rqf::ExitCode(status);
  }
  return 0;
}
