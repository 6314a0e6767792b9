# rqf-render: offscreen videos of greedy episodes. OpenGL through EGL only (Mesa's surfaceless platform):
# with libGL linked as well, MuJoCo's GL loader fails ("gladLoadGL error"), so the targets name OpenGL::EGL
# and never OpenGL::GL. Encoding with Debian's FFmpeg libraries, found by pkg-config.
find_package(OpenGL COMPONENTS EGL)
find_package(PkgConfig)
if(PkgConfig_FOUND)
  pkg_check_modules(LIBAV IMPORTED_TARGET libavcodec libavformat libavutil libswscale)
endif()
if(NOT OpenGL_EGL_FOUND OR NOT LIBAV_FOUND)
  message(FATAL_ERROR "rqf-render needs libegl-dev and libavcodec-dev libavformat-dev libavutil-dev "
                      "libswscale-dev (deploy/setup.sh installs them), or configure with -DRQF_RENDER=OFF")
endif()
add_library(rqf_render STATIC offscreen_gl.cc ant_renderer.cc video_writer.cc greedy_rollout.cc)
target_link_libraries(rqf_render PUBLIC rqf_actor_core rqf_actor_worker rqf_learner_engine rqf_config OpenGL::EGL PkgConfig::LIBAV)
add_executable(rqf-render render_main.cc)
target_link_libraries(rqf-render PRIVATE rqf_render rqf_process CLI11::CLI11 spdlog::spdlog)
