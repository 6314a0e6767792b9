# rqf_process: what every rqf executable shares — logs with levels to stderr and a file, SIGINT/SIGTERM as a
# stop request, the one-line JSON events on stdout that launchers and tests read.
add_library(rqf_process STATIC logging.cc stop_signal.cc)
target_link_libraries(rqf_process PUBLIC spdlog::spdlog Threads::Threads)
