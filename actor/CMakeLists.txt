# actor/: the multi-agent Ant environment (rqf_env). MuJoCo 2.2 from Debian (needs libqhull-dev for its target).
find_package(mujoco REQUIRED)

add_library(rqf_env
  mujoco_handlers.cc
  ant_model.cc
  malfunction.cc
  ant_env.cc
  vector_env.cc)
target_link_libraries(rqf_env PUBLIC mujoco::mujoco spdlog::spdlog Threads::Threads)
# Default asset folder, so the model is found whatever the working directory; $RQF_ASSET_DIR overrides it.
target_compile_definitions(rqf_env PRIVATE RQF_ASSET_DIR="${CMAKE_CURRENT_SOURCE_DIR}/assets")

# The acting policy (rqf_policy), kept in its own file by its owner.
include(${CMAKE_CURRENT_SOURCE_DIR}/policy.cmake)
