#include "actor/ant_model.h"

#include <gtest/gtest.h>
#include <mujoco/mujoco.h>
#include <stdlib.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "actor/ant_env.h"
#include "actor/mujoco_handlers.h"

namespace rqf {
namespace {

std::string ReadFile(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(AntModelTest, LoadsTheShippedModelWithTheAntsSizesAndMass) {
  auto ant = AntModel::Load();
  const mjModel* m = ant->model();
  EXPECT_EQ(m->nq, 15);
  EXPECT_EQ(m->nv, 14);
  EXPECT_EQ(m->nu, 8);
  EXPECT_EQ(m->opt.integrator, mjINT_RK4);
  EXPECT_DOUBLE_EQ(m->opt.timestep, 0.01);
  EXPECT_DOUBLE_EQ(ant->env_dt(5), 0.05);
  double mass = 0.0;
  for (int b = 0; b < m->nbody; ++b) mass += m->body_mass[b];
  EXPECT_NEAR(mass, 0.911, 0.001);
  // The small <size> keeps an mjData well under a megabyte.
  EXPECT_LE(m->nstack * sizeof(mjtNum) + m->nbuffer, 1u << 20);
}

TEST(AntModelTest, MapsEachAgentToItsOwnLegsJointsAndMotors) {
  auto ant = AntModel::Load();
  const mjModel* m = ant->model();
  for (int agent = 0; agent < kNumAgents; ++agent) {
    const std::string n = std::to_string(agent + 1);
    const LegIndices& leg = ant->leg(agent);
    int hip = mj_name2id(m, mjOBJ_JOINT, ("hip_" + n).c_str());
    int ankle = mj_name2id(m, mjOBJ_JOINT, ("ankle_" + n).c_str());
    EXPECT_EQ(leg.hip_qpos, m->jnt_qposadr[hip]);
    EXPECT_EQ(leg.ankle_qpos, m->jnt_qposadr[ankle]);
    EXPECT_EQ(m->actuator_trnid[2 * leg.hip_actuator], hip);
    EXPECT_EQ(m->actuator_trnid[2 * leg.ankle_actuator], ankle);
    EXPECT_DOUBLE_EQ(m->actuator_gear[6 * leg.hip_actuator], 150.0);
  }
  // The shipped actuator order is the standard Ant's: hip4, ankle4, hip1, ankle1, ...
  EXPECT_EQ(ant->leg(3).hip_actuator, 0);
  EXPECT_EQ(ant->leg(0).hip_actuator, 2);
}

TEST(AntModelTest, EnvironmentVariableOverridesTheCompiledAssetFolder) {
  const std::string compiled = ResolveAntModelPath();
  ::setenv(kAssetDirEnvVar, "/nonexistent/assets", 1);
  EXPECT_EQ(ResolveAntModelPath(), "/nonexistent/assets/ant.xml");
  EXPECT_EQ(ResolveAntModelPath("/explicit/ant.xml"), "/explicit/ant.xml");
  EXPECT_THROW(AntModel::Load(), std::runtime_error);
  ::unsetenv(kAssetDirEnvVar);
  EXPECT_EQ(ResolveAntModelPath(), compiled);
  EXPECT_TRUE(std::filesystem::is_regular_file(compiled));
}

TEST(AntModelTest, RejectsAModelThatIsNotTheAnt) {
  EXPECT_THROW(AntModel::FromXmlString("<mujoco><worldbody><body><joint type='free'/>"
                                       "<geom size='0.1'/></body></worldbody></mujoco>"),
               std::runtime_error);
  EXPECT_THROW(AntModel::FromXmlString("<mujoco><notatag/></mujoco>"), std::runtime_error);
}

TEST(MujocoHandlersTest, MujocoErrorInsideAStepEndsTheEpisodeInsteadOfExiting) {
  // A stack that fits the Ant in the air but not with floor contacts: mj_step raises mju_error deep inside
  // MuJoCo once the feet touch down. (1034 mjtNums are needed; the shipped model has 20000.)
  std::string xml = ReadFile(ResolveAntModelPath());
  const std::string size = "nstack=\"20000\"";
  ASSERT_NE(xml.find(size), std::string::npos);
  xml.replace(xml.find(size), size.size(), "nstack=\"1000\"");
  auto tiny = AntModel::FromXmlString(xml);

  mjData* raw = mj_makeData(tiny->model());
  bool thrown = false;
  for (int t = 0; t < 200 && !thrown; ++t) {
    try {
      mj_step(tiny->model(), raw);
    } catch (const MujocoError&) {
      thrown = true;
    }
  }
  mj_deleteData(raw);
  EXPECT_TRUE(thrown);

  AntEnv env(tiny, AntEnvConfig{.max_episode_steps = 1000});
  env.Reset(1);
  StepResult r;
  for (int t = 0; t < 200 && !r.done(); ++t) r = env.Step(JointAction{});
  EXPECT_TRUE(r.diverged);
  EXPECT_TRUE(r.truncated);
  EXPECT_NO_THROW(env.Reset());  // the env, the process and the model carry on
}

}  // namespace
}  // namespace rqf
