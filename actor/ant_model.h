// The Ant's compiled MuJoCo model, loaded once per process and shared read-only by every environment.
//
// Besides owning the mjModel, it resolves and checks the 4x2 partition once (which qpos/dof/actuator/body
// indices belong to which agent), so the per-step code indexes arrays and never looks names up.
#pragma once

#include <mujoco/mujoco.h>

#include <array>
#include <memory>
#include <string>

#include "actor/ant_layout.h"

namespace rqf {

// Name of the environment variable that overrides the compiled-in asset folder.
inline constexpr char kAssetDirEnvVar[] = "RQF_ASSET_DIR";
// File name of the Ant model inside the asset folder.
inline constexpr char kAntModelFile[] = "ant.xml";

// Path of the Ant MJCF. Precedence: `explicit_path` if non-empty, then $RQF_ASSET_DIR/ant.xml, then the
// source tree's actor/assets/ant.xml compiled in at build time. Independent of the working directory.
std::string ResolveAntModelPath(const std::string& explicit_path = "");

// Indices of one agent's leg in the model's arrays.
struct LegIndices {
  int hip_qpos = -1;        // index into qpos (nq)
  int ankle_qpos = -1;      // index into qpos (nq)
  int hip_dof = -1;         // index into qvel / qfrc_applied (nv)
  int ankle_dof = -1;       // index into qvel / qfrc_applied (nv)
  int hip_actuator = -1;    // index into ctrl (nu)
  int ankle_actuator = -1;  // index into ctrl (nu)
  // The leg's three bodies, torso outwards: welded stub, thigh (after the hip), foot (after the ankle).
  std::array<int, 3> bodies = {-1, -1, -1};
};

class AntModel {
 public:
  // Loads and checks the MJCF at ResolveAntModelPath(path). Throws std::runtime_error with MuJoCo's
  // message if the file does not compile, or if it is not a 4-leg Ant (names, sizes, joint kinds).
  // Installs the project's MuJoCo handlers first.
  static std::shared_ptr<const AntModel> Load(const std::string& path = "");

  // Same checks, on a model compiled from an MJCF string (tests).
  static std::shared_ptr<const AntModel> FromXmlString(const std::string& xml);

  ~AntModel();
  AntModel(const AntModel&) = delete;
  AntModel& operator=(const AntModel&) = delete;

  const mjModel* model() const { return model_; }
  const std::string& path() const { return path_; }
  const LegIndices& leg(int agent) const { return legs_.at(agent); }
  int torso_body() const { return torso_body_; }
  // Duration of one env step in seconds (timestep x frame_skip).
  double env_dt(int frame_skip) const { return model_->opt.timestep * frame_skip; }

 private:
  AntModel(mjModel* model, std::string path);
  void ResolvePartition();  // throws std::runtime_error if the model is not the Ant

  mjModel* model_;
  std::string path_;
  int torso_body_ = -1;
  std::array<LegIndices, kNumAgents> legs_;
};

}  // namespace rqf
