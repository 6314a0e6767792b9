#include "actor/ant_model.h"

#include <spdlog/spdlog.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <system_error>

#include "actor/mujoco_handlers.h"
#include "common/process/executable_dir.h"

#ifndef RQF_ASSET_DIR
#error "RQF_ASSET_DIR (the source tree's actor/assets) must be defined by the build"
#endif

namespace rqf {
namespace {

int NameToId(const mjModel* m, mjtObj type, const std::string& name) {
  int id = mj_name2id(m, type, name.c_str());
  if (id < 0) throw std::runtime_error("Ant model: missing " + name);
  return id;
}

int HingeJoint(const mjModel* m, const std::string& name) {
  int id = NameToId(m, mjOBJ_JOINT, name);
  if (m->jnt_type[id] != mjJNT_HINGE) throw std::runtime_error("Ant model: " + name + " is not a hinge");
  return id;
}

int MotorOf(const mjModel* m, const std::string& name, int joint) {
  int id = NameToId(m, mjOBJ_ACTUATOR, name);
  if (m->actuator_trntype[id] != mjTRN_JOINT || m->actuator_trnid[2 * id] != joint) {
    throw std::runtime_error("Ant model: actuator " + name + " does not drive joint " + name);
  }
  return id;
}

}  // namespace

std::string ResolveAntModelPath(const std::string& explicit_path) {
  if (!explicit_path.empty()) return explicit_path;
  const char* env_dir = std::getenv(kAssetDirEnvVar);
  if (env_dir != nullptr && env_dir[0] != '\0') return (std::filesystem::path(env_dir) / kAntModelFile).string();
  // An installed binary (cmake --install) reads the model installed with it, <prefix>/share/rqf/assets; a
  // binary in the build tree the source tree's.
  const std::filesystem::path installed = ExecutableDirectory() / ".." / "share" / "rqf" / "assets" / kAntModelFile;
  std::error_code error;
  if (!ExecutableDirectory().empty() && std::filesystem::is_regular_file(installed, error)) {
    return installed.lexically_normal().string();
  }
  return (std::filesystem::path(RQF_ASSET_DIR) / kAntModelFile).string();
}

std::shared_ptr<const AntModel> AntModel::Load(const std::string& path) {
  InstallMujocoHandlers();
  std::string resolved = ResolveAntModelPath(path);
  if (!std::filesystem::is_regular_file(resolved)) {
    throw std::runtime_error("Ant model: no file at " + resolved + " (set " + kAssetDirEnvVar +
                             " or pass a path)");
  }
  char error[1024] = {0};
  mjModel* m = mj_loadXML(resolved.c_str(), nullptr, error, sizeof(error));
  if (m == nullptr) throw std::runtime_error("Ant model: cannot compile " + resolved + ": " + error);
  std::shared_ptr<AntModel> ant(new AntModel(m, resolved));
  ant->ResolvePartition();
  spdlog::info("Loaded Ant model {} (nq={}, nv={}, nu={}, timestep={} s)", resolved, m->nq, m->nv, m->nu,
               m->opt.timestep);
  return ant;
}

std::shared_ptr<const AntModel> AntModel::FromXmlString(const std::string& xml) {
  // mj_loadXML reads files only (2.2 has no string loader besides a VFS); a private temporary file is
  // simplest.
  std::string tmp = (std::filesystem::temp_directory_path() / "rqf_ant_XXXXXX.xml").string();
  int fd = ::mkstemps(tmp.data(), 4);
  if (fd < 0) throw std::runtime_error("Ant model: cannot create a temporary file in " + tmp);
  ::close(fd);
  {
    std::ofstream out(tmp);
    out << xml;
    if (!out) throw std::runtime_error("Ant model: cannot write " + tmp);
  }
  try {
    auto ant = Load(tmp);
    std::filesystem::remove(tmp);
    return ant;
  } catch (...) {
    std::filesystem::remove(tmp);
    throw;
  }
}

AntModel::AntModel(mjModel* model, std::string path) : model_(model), path_(std::move(path)) {}

AntModel::~AntModel() { mj_deleteModel(model_); }

void AntModel::ResolvePartition() {
  const mjModel* m = model_;
  if (m->nq != 15 || m->nv != 14 || m->nu != 8) {
    throw std::runtime_error("Ant model: expected nq=15, nv=14, nu=8, got nq=" + std::to_string(m->nq) +
                             ", nv=" + std::to_string(m->nv) + ", nu=" + std::to_string(m->nu));
  }
  torso_body_ = NameToId(m, mjOBJ_BODY, "torso");
  int root = NameToId(m, mjOBJ_JOINT, "root");
  if (m->jnt_type[root] != mjJNT_FREE || m->jnt_qposadr[root] != 0 || m->jnt_dofadr[root] != 0 ||
      m->jnt_bodyid[root] != torso_body_) {
    throw std::runtime_error("Ant model: 'root' must be the torso's free joint at qpos[0:7]");
  }
  for (int agent = 0; agent < kNumAgents; ++agent) {
    const std::string n = std::to_string(agent + 1);
    int hip = HingeJoint(m, "hip_" + n);
    int ankle = HingeJoint(m, "ankle_" + n);
    LegIndices& leg = legs_[agent];
    leg.hip_qpos = m->jnt_qposadr[hip];
    leg.ankle_qpos = m->jnt_qposadr[ankle];
    leg.hip_dof = m->jnt_dofadr[hip];
    leg.ankle_dof = m->jnt_dofadr[ankle];
    leg.hip_actuator = MotorOf(m, "hip_" + n, hip);
    leg.ankle_actuator = MotorOf(m, "ankle_" + n, ankle);
    leg.bodies = {NameToId(m, mjOBJ_BODY, "leg_" + n), NameToId(m, mjOBJ_BODY, "aux_" + n),
                  NameToId(m, mjOBJ_BODY, "foot_" + n)};
    if (m->jnt_bodyid[hip] != leg.bodies[1] || m->jnt_bodyid[ankle] != leg.bodies[2]) {
      throw std::runtime_error("Ant model: hip_" + n + "/ankle_" + n + " are not on aux_" + n + "/foot_" + n);
    }
  }
}

}  // namespace rqf
