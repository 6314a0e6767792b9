// The trained policy of one agent as an ONNX model: its coefficient network, observation (42) -> basis
// coefficients (K), with everything a runtime needs to act from the coefficients in the model's metadata.
//
// The graph, opset 13, batch dimension "batch":
//   observation [batch, obs_dim] --Gemm(W_0, b_0)--Tanh--> ... --Gemm(W_L, b_L)--> coefficients [batch, K]
// Initialisers layer<l>.weight [out_l, in_l] (row-major, the nn.Linear layout) and layer<l>.bias [out_l];
// the hidden layers apply the network's activation (Tanh or Relu), the output layer is linear.
//
// Q(o, a) = sum_k coefficients[k] * term_scale[k] * phi_k(a) over a in [-1, 1]^action_dim, with the basis of
// common/learning/basis.h. metadata_props (all "rqf.*", values as text):
//   rqf.format                "rqf-policy-coefficients/1"
//   rqf.agent, rqf.num_agents  which agent's network this is
//   rqf.basis.family, rqf.basis.order, rqf.basis.action_dim
//   rqf.basis.exponents       one exponent vector per term, in the term order: "0 0;0 1;0 2;1 0;1 1;2 0"
//   rqf.basis.term_scale      K numbers (1, or 1/||k||^2 with network.inverse_norm_scaling)
//   rqf.action.low, rqf.action.high, rqf.action.names   "-1 -1", "1 1", "hip ankle"
//   rqf.observation.layout    the 42 entries by name and offset (actor/ant_env.h, obs_index)
//   rqf.activation, rqf.algorithm, rqf.run_id, rqf.config_hash (16 hex digits), rqf.weights_version,
//   rqf.updates
#pragma once

#include <filesystem>
#include <string>

#include "common/status.h"
#include "idl/checkpoint.pb.h"
#include "onnx/onnx_pb.h"

namespace rqf {

inline constexpr int kPolicyOnnxOpset = 13;
inline constexpr const char* kPolicyOnnxFormat = "rqf-policy-coefficients/1";

// The model of agent `agent` of a checkpoint. kInvalidArgument when the agent does not exist or its weights do
// not fit the checkpoint's config.
StatusOr<onnx::ModelProto> PolicyModel(const checkpoint::Checkpoint& checkpoint, int agent);

// Runs onnx::checker::check_model on `model`, then writes it to `path` atomically. kInvalidArgument with the
// checker's message when it refuses the model (nothing is written).
Status CheckAndWriteModel(const onnx::ModelProto& model, const std::filesystem::path& path);

// The value of metadata key `key`, or "" when the model has none.
std::string MetadataValue(const onnx::ModelProto& model, const std::string& key);

}  // namespace rqf
