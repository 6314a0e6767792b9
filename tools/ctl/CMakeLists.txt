# tools/ctl: rqf-ctl, live control of a running learner over rqf/command (idl/command.idl).
add_library(rqf_ctl_command STATIC command_builder.cc)
target_link_libraries(rqf_ctl_command PUBLIC rqf_idl)

add_executable(rqf-ctl ctl_main.cc)
target_link_libraries(rqf-ctl PRIVATE rqf_ctl_command rqf_learner_engine rqf_process rqf_transport_config rqf_config
                      CLI11::CLI11 spdlog::spdlog Threads::Threads)
