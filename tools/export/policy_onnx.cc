#include "tools/export/policy_onnx.h"

#include <fmt/core.h>

#include <string>
#include <vector>

#include "actor/ant_env.h"
#include "actor/ant_layout.h"
#include "common/atomic_file.h"
#include "common/config/config_hash.h"
#include "common/config/learning_specs.h"
#include "common/learning/basis.h"
#include "onnx/checker.h"

namespace rqf {
namespace {

// "from-to name" entries of the per-agent observation, from obs_index (actor/ant_env.h).
std::string ObservationLayout() {
  using namespace obs_index;
  struct Entry {
    int first, count;
    const char* name;
  };
  const Entry entries[] = {
      {kHipAngle, 1, "hip_angle (rad)"},
      {kAnkleAngle, 1, "ankle_angle (rad)"},
      {kHipVelocity, 1, "hip_velocity (rad/s)"},
      {kAnkleVelocity, 1, "ankle_velocity (rad/s)"},
      {kTorsoContactForce, kContactForceValues, "torso_contact_force (torque xyz, force xyz; clipped to +-1)"},
      {kLegContactForce, 3 * kContactForceValues, "leg_contact_force (stub, thigh, foot; 6 each, clipped to +-1)"},
      {kOtherHipAngles, 3, "other_hip_angles (rad; the other agents in increasing order)"},
      {kTorsoHeight, 1, "torso_height (m)"},
      {kTorsoQuaternion, 4, "torso_quaternion (w x y z)"},
      {kTorsoVelocity, 6, "torso_velocity (linear xyz m/s world, angular xyz rad/s torso frame)"},
  };
  std::string text;
  for (const Entry& e : entries) {
    if (!text.empty()) text += ";";
    text += e.count == 1 ? fmt::format("{} {}", e.first, e.name)
                         : fmt::format("{}-{} {}", e.first, e.first + e.count - 1, e.name);
  }
  return text;
}

template <typename T>
std::string Joined(const std::vector<T>& values, const char* separator = " ") {
  std::string text;
  for (size_t i = 0; i < values.size(); ++i) {
    if (i > 0) text += separator;
    text += fmt::format("{}", values[i]);
  }
  return text;
}

void AddMetadata(onnx::ModelProto* model, const std::string& key, const std::string& value) {
  onnx::StringStringEntryProto* entry = model->add_metadata_props();
  entry->set_key(key);
  entry->set_value(value);
}

void SetFloatTensorType(onnx::ValueInfoProto* value, const std::string& name, int columns) {
  value->set_name(name);
  onnx::TypeProto_Tensor* tensor = value->mutable_type()->mutable_tensor_type();
  tensor->set_elem_type(onnx::TensorProto::FLOAT);
  tensor->mutable_shape()->add_dim()->set_dim_param("batch");
  tensor->mutable_shape()->add_dim()->set_dim_value(columns);
}

onnx::TensorProto* AddInitializer(onnx::GraphProto* graph, const std::string& name, std::vector<int64_t> dims) {
  onnx::TensorProto* tensor = graph->add_initializer();
  tensor->set_name(name);
  tensor->set_data_type(onnx::TensorProto::FLOAT);
  for (int64_t d : dims) tensor->add_dims(d);
  return tensor;
}

}  // namespace

StatusOr<onnx::ModelProto> PolicyModel(const checkpoint::Checkpoint& checkpoint, int agent) {
  if (agent < 0 || agent >= checkpoint.agents_size()) {
    return InvalidArgumentError(fmt::format("agent {}: the checkpoint has agents 0..{}", agent,
                                            checkpoint.agents_size() - 1));
  }
  const config::RunConfig& config = checkpoint.config();
  const QFunctionalSpec spec = QFunctionalSpecFromConfig(config, kObsDim, kActionDim);
  const MlpSpec net = spec.network_spec();
  const checkpoint::AgentState& state = checkpoint.agents(agent);
  if (state.prediction_size() != net.num_parameters()) {
    return InvalidArgumentError(fmt::format("agent {} has {} parameters; the config's network has {}", agent,
                                            state.prediction_size(), net.num_parameters()));
  }
  const Basis<double> basis(spec.basis);

  onnx::ModelProto model;
  model.set_ir_version(onnx::IR_VERSION);
  model.set_producer_name("rqf-export");
  model.set_producer_version(RQF_VERSION);
  model.set_doc_string(fmt::format(
      "rqf policy, agent {}: observation [batch, {}] -> basis coefficients [batch, {}]; "
      "Q(o, a) = sum_k coefficients[k] term_scale[k] phi_k(a), a in [-1, 1]^{} (metadata rqf.*)",
      agent, net.input_dim, net.output_dim, spec.basis.action_dim));
  onnx::OperatorSetIdProto* opset = model.add_opset_import();
  opset->set_domain("");
  opset->set_version(kPolicyOnnxOpset);

  onnx::GraphProto* graph = model.mutable_graph();
  graph->set_name(fmt::format("rqf_agent{}_coefficients", agent));
  SetFloatTensorType(graph->add_input(), "observation", net.input_dim);
  SetFloatTensorType(graph->add_output(), "coefficients", net.output_dim);

  // The flat parameter vector is, per layer, W_l (out x in, column-major) then b_l (common/learning/mlp.h).
  const float* p = state.prediction().data();
  std::string input = "observation";
  for (int l = 0; l < net.num_layers(); ++l) {
    const int in = net.layer_input(l), out = net.layer_output(l);
    const std::string weight = fmt::format("layer{}.weight", l), bias = fmt::format("layer{}.bias", l);
    onnx::TensorProto* w = AddInitializer(graph, weight, {out, in});
    for (int r = 0; r < out; ++r) {
      for (int c = 0; c < in; ++c) w->add_float_data(p[r + int64_t(c) * out]);  // row-major [out, in]
    }
    p += int64_t(out) * in;
    onnx::TensorProto* b = AddInitializer(graph, bias, {out});
    for (int r = 0; r < out; ++r) b->add_float_data(p[r]);
    p += out;

    const bool last = l == net.num_layers() - 1;
    const std::string linear = last ? "coefficients" : fmt::format("layer{}.linear", l);
    onnx::NodeProto* gemm = graph->add_node();
    gemm->set_op_type("Gemm");
    gemm->set_name(fmt::format("layer{}.gemm", l));
    gemm->add_input(input);
    gemm->add_input(weight);
    gemm->add_input(bias);
    gemm->add_output(linear);
    onnx::AttributeProto* trans_b = gemm->add_attribute();
    trans_b->set_name("transB");
    trans_b->set_type(onnx::AttributeProto::INT);
    trans_b->set_i(1);  // Y = X W^T + b, W as nn.Linear holds it
    if (last) break;
    onnx::NodeProto* activation = graph->add_node();
    activation->set_op_type(net.activation == Activation::kTanh ? "Tanh" : "Relu");
    activation->set_name(fmt::format("layer{}.{}", l, ActivationName(net.activation)));
    activation->add_input(linear);
    input = fmt::format("layer{}.out", l);
    activation->add_output(input);
  }

  std::vector<std::string> exponents;
  for (const std::vector<int>& k : basis.exponents()) exponents.push_back(Joined(k));
  std::vector<double> scale(basis.term_scale().data(), basis.term_scale().data() + basis.size());
  AddMetadata(&model, "rqf.format", kPolicyOnnxFormat);
  AddMetadata(&model, "rqf.agent", std::to_string(agent));
  AddMetadata(&model, "rqf.num_agents", std::to_string(checkpoint.agents_size()));
  AddMetadata(&model, "rqf.basis.family", BasisFamilyName(spec.basis.family));
  AddMetadata(&model, "rqf.basis.order", std::to_string(spec.basis.order));
  AddMetadata(&model, "rqf.basis.action_dim", std::to_string(spec.basis.action_dim));
  AddMetadata(&model, "rqf.basis.exponents", Joined(exponents, ";"));
  AddMetadata(&model, "rqf.basis.term_scale", Joined(scale));
  AddMetadata(&model, "rqf.action.low", Joined(std::vector<int>(size_t(spec.basis.action_dim), -1)));
  AddMetadata(&model, "rqf.action.high", Joined(std::vector<int>(size_t(spec.basis.action_dim), 1)));
  AddMetadata(&model, "rqf.action.names", "hip ankle");
  AddMetadata(&model, "rqf.observation.layout", ObservationLayout());
  AddMetadata(&model, "rqf.activation", ActivationName(net.activation));
  AddMetadata(&model, "rqf.algorithm", config::LearnerConfig::Algorithm_Name(config.learner().algorithm()));
  AddMetadata(&model, "rqf.run_id", checkpoint.run_id());
  AddMetadata(&model, "rqf.config_hash", ConfigHashHex(checkpoint.config_hash()));
  AddMetadata(&model, "rqf.weights_version", std::to_string(checkpoint.weights_version()));
  AddMetadata(&model, "rqf.updates", std::to_string(checkpoint.counters().updates()));
  return model;
}

Status CheckAndWriteModel(const onnx::ModelProto& model, const std::filesystem::path& path) {
  try {
    onnx::checker::check_model(model);
  } catch (const std::exception& e) {
    return InvalidArgumentError(std::string("the ONNX checker refuses the model: ") + e.what());
  }
  std::string bytes;
  if (!model.SerializeToString(&bytes)) return InternalError("serialising the ONNX model");
  return WriteFileAtomically(path, bytes);
}

std::string MetadataValue(const onnx::ModelProto& model, const std::string& key) {
  for (const onnx::StringStringEntryProto& entry : model.metadata_props()) {
    if (entry.key() == key) return entry.value();
  }
  return "";
}

}  // namespace rqf
