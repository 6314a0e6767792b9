// The ONNX model and the .npz archive of a policy: the graph's layers, what the ONNX checker says, that the
// initialisers reproduce the coefficient network, the metadata, and the refusals.
#include "tools/export/policy_onnx.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>

#include "actor/ant_layout.h"
#include "common/config/config_hash.h"
#include "common/config/learning_specs.h"
#include "common/learning/q_functional.h"
#include "tests/learner/learner_test_util.h"
#include "tools/export/npz_writer.h"

namespace rqf {
namespace {

// A checkpoint of the small test config (one hidden layer of 32) with initialised random networks.
checkpoint::Checkpoint SmallCheckpoint(const std::string& extra = "") {
  checkpoint::Checkpoint ckpt;
  *ckpt.mutable_config() = testing::SmallConfig(extra);
  ckpt.set_run_id("export-test");
  ckpt.set_config_hash(ConfigHash(ckpt.config()));
  ckpt.set_weights_version(7);
  ckpt.mutable_counters()->set_updates(70);
  const QFunctionalSpec spec = QFunctionalSpecFromConfig(ckpt.config(), kObsDim, kActionDim);
  Rng rng(11);
  for (int j = 0; j < kNumAgents; ++j) {
    QFunctional<float> q(spec);
    q.network().Initialize(rng);
    checkpoint::AgentState* agent = ckpt.add_agents();
    agent->set_agent(j);
    const Vector<float>& p = q.network().parameters();
    agent->mutable_prediction()->Add(p.data(), p.data() + p.size());
  }
  return ckpt;
}

// The model's output on one observation, by its own initialisers: y = act(x W^T + b) layer by layer.
std::vector<double> EvaluateByHand(const onnx::ModelProto& model, const std::vector<float>& observation) {
  std::map<std::string, const onnx::TensorProto*> tensors;
  for (const onnx::TensorProto& t : model.graph().initializer()) tensors[t.name()] = &t;
  std::map<std::string, std::vector<double>> values{{"observation", {observation.begin(), observation.end()}}};
  for (const onnx::NodeProto& node : model.graph().node()) {
    const std::vector<double>& x = values.at(node.input(0));
    std::vector<double> y;
    if (node.op_type() == "Gemm") {
      const onnx::TensorProto& w = *tensors.at(node.input(1));
      const onnx::TensorProto& b = *tensors.at(node.input(2));
      const int64_t out = w.dims(0), in = w.dims(1);
      EXPECT_EQ(in, int64_t(x.size()));
      for (int64_t r = 0; r < out; ++r) {
        double sum = b.float_data(int(r));
        for (int64_t c = 0; c < in; ++c) sum += double(w.float_data(int(r * in + c))) * x[c];
        y.push_back(sum);
      }
    } else if (node.op_type() == "Tanh") {
      for (double v : x) y.push_back(std::tanh(v));
    } else {
      ADD_FAILURE() << "unexpected node " << node.op_type();
    }
    values[node.output(0)] = y;
  }
  return values.at("coefficients");
}

TEST(PolicyOnnxTest, TheGraphIsTheCoefficientNetworkLayerByLayerAndPassesTheChecker) {
  const checkpoint::Checkpoint ckpt = SmallCheckpoint();
  auto model = PolicyModel(ckpt, 2);
  ASSERT_TRUE(model.ok()) << model.status().ToString();
  std::vector<std::string> ops;
  for (const auto& node : model->graph().node()) ops.push_back(node.op_type());
  EXPECT_EQ(ops, (std::vector<std::string>{"Gemm", "Tanh", "Gemm"}));
  ASSERT_EQ(model->graph().initializer_size(), 4);
  EXPECT_EQ(model->graph().initializer(0).name(), "layer0.weight");
  EXPECT_EQ(model->graph().initializer(0).dims(0), 32);  // [out, in], as nn.Linear holds it
  EXPECT_EQ(model->graph().initializer(0).dims(1), kObsDim);
  EXPECT_EQ(model->graph().initializer(2).dims(0), 6);  // K = 6 coefficients
  EXPECT_EQ(model->graph().output(0).name(), "coefficients");
  EXPECT_EQ(model->opset_import(0).version(), kPolicyOnnxOpset);

  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "rqf-policy-onnx-test";
  std::filesystem::create_directories(dir);
  ASSERT_TRUE(CheckAndWriteModel(*model, dir / "agent2.onnx").ok());
  onnx::ModelProto read;
  std::ifstream in(dir / "agent2.onnx", std::ios::binary);
  ASSERT_TRUE(read.ParseFromIstream(&in));
  EXPECT_EQ(read.graph().node_size(), 3);
  std::filesystem::remove_all(dir);
}

TEST(PolicyOnnxTest, TheInitialisersReproduceTheAgentsCoefficients) {
  const checkpoint::Checkpoint ckpt = SmallCheckpoint();
  const QFunctionalSpec spec = QFunctionalSpecFromConfig(ckpt.config(), kObsDim, kActionDim);
  Rng rng(5);
  for (int agent : {0, 3}) {
    auto model = PolicyModel(ckpt, agent);
    ASSERT_TRUE(model.ok());
    QFunctional<double> q(spec);
    const auto& p = ckpt.agents(agent).prediction();
    for (int i = 0; i < p.size(); ++i) q.network().parameters()[i] = p[i];
    for (int trial = 0; trial < 5; ++trial) {
      std::vector<float> observation(kObsDim);
      Matrix<double> column(kObsDim, 1);
      for (int i = 0; i < kObsDim; ++i) column(i, 0) = observation[i] = float(rng.Uniform(-2, 2));
      MlpWorkspace<double> ws;
      q.Coefficients(column, &ws);
      const std::vector<double> onnx_out = EvaluateByHand(*model, observation);
      ASSERT_EQ(onnx_out.size(), 6u);
      for (int k = 0; k < 6; ++k) EXPECT_NEAR(onnx_out[k], ws.output()(k, 0), 1e-9) << "agent " << agent;
    }
  }
}

TEST(PolicyOnnxTest, TheMetadataDescribesTheBasisTheActionsAndTheRun) {
  const checkpoint::Checkpoint ckpt = SmallCheckpoint("network { inverse_norm_scaling: true }");
  auto model = PolicyModel(ckpt, 1);
  ASSERT_TRUE(model.ok());
  EXPECT_EQ(MetadataValue(*model, "rqf.format"), kPolicyOnnxFormat);
  EXPECT_EQ(MetadataValue(*model, "rqf.agent"), "1");
  EXPECT_EQ(MetadataValue(*model, "rqf.basis.family"), "polynomial");
  EXPECT_EQ(MetadataValue(*model, "rqf.basis.order"), "2");
  EXPECT_EQ(MetadataValue(*model, "rqf.basis.exponents"), "0 0;0 1;0 2;1 0;1 1;2 0");
  EXPECT_EQ(MetadataValue(*model, "rqf.basis.term_scale"), "1 1 0.25 1 0.5 0.25");  // 1 / ||k||^2
  EXPECT_EQ(MetadataValue(*model, "rqf.action.low"), "-1 -1");
  EXPECT_EQ(MetadataValue(*model, "rqf.action.high"), "1 1");
  EXPECT_EQ(MetadataValue(*model, "rqf.weights_version"), "7");
  EXPECT_EQ(MetadataValue(*model, "rqf.run_id"), "export-test");
  EXPECT_EQ(MetadataValue(*model, "rqf.config_hash").size(), 16u);
  EXPECT_NE(MetadataValue(*model, "rqf.observation.layout").find("31 torso_height (m)"), std::string::npos);
  EXPECT_NE(MetadataValue(*model, "rqf.observation.layout").find("36-41 torso_velocity"), std::string::npos);
}

TEST(PolicyOnnxTest, AMissingAgentOrWeightsThatDoNotFitAreRefused) {
  checkpoint::Checkpoint ckpt = SmallCheckpoint();
  EXPECT_EQ(PolicyModel(ckpt, 4).status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(PolicyModel(ckpt, -1).status().code(), StatusCode::kInvalidArgument);
  ckpt.mutable_agents(0)->mutable_prediction()->RemoveLast();
  const auto refused = PolicyModel(ckpt, 0);
  EXPECT_EQ(refused.status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(refused.status().message().find("parameters"), std::string::npos);
}

TEST(PolicyOnnxTest, AModelTheCheckerRefusesIsNotWritten) {
  auto model = PolicyModel(SmallCheckpoint(), 0);
  ASSERT_TRUE(model.ok());
  model->mutable_graph()->mutable_node(1)->set_input(0, "no-such-value");
  const std::filesystem::path path = std::filesystem::temp_directory_path() / "rqf-refused.onnx";
  std::filesystem::remove(path);
  const Status status = CheckAndWriteModel(*model, path);
  EXPECT_EQ(status.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(status.message().find("ONNX checker"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(path));
}

TEST(NpzWriterTest, EveryArrayIsAStoredZipMemberWhoseNpyDataStartsOn64Bytes) {
  NpzWriter npz;
  npz.AddFloat32("w", {2, 3}, {1, 2, 3, 4, 5, 6});
  npz.AddInt64("k", {2}, {7, 8});
  const std::string zip = npz.Archive();
  // Local headers at 0 and after the first member; the end record names two entries.
  EXPECT_EQ(zip.substr(0, 4), std::string("PK\x03\x04", 4));
  const size_t end = zip.size() - 22;
  EXPECT_EQ(zip.substr(end, 4), std::string("PK\x05\x06", 4));
  EXPECT_EQ(uint8_t(zip[end + 10]), 2);
  // The first member's .npy: magic, then a header dict whose end (with the preamble) is 64-byte aligned.
  const size_t npy = 30 + std::string("w.npy").size();
  EXPECT_EQ(zip.substr(npy, 6), "\x93NUMPY");
  const size_t header_len = uint8_t(zip[npy + 8]) | (size_t(uint8_t(zip[npy + 9])) << 8);
  EXPECT_EQ((10 + header_len) % 64, 0u);
  const std::string header = zip.substr(npy + 10, header_len);
  EXPECT_NE(header.find("'descr': '<f4'"), std::string::npos);
  EXPECT_NE(header.find("'shape': (2, 3)"), std::string::npos);
  float first = 0;
  std::memcpy(&first, zip.data() + npy + 10 + header_len, sizeof(float));
  EXPECT_EQ(first, 1.0f);
  EXPECT_THROW(npz.AddFloat32("bad", {4}, {1, 2}), std::invalid_argument);
}

}  // namespace
}  // namespace rqf
