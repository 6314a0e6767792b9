# A project outside rqf that uses the installed learning core the way a user would: find_package(rqf).
cmake_minimum_required(VERSION 3.22)
project(rqf_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(rqf 0.1 REQUIRED)
add_executable(one_rqf_update one_rqf_update.cc)
target_link_libraries(one_rqf_update PRIVATE rqf::core)
