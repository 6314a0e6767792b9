cmake_minimum_required(VERSION 3.22)
project(rqf VERSION 0.1.0 DESCRIPTION "Relational Q-Functionals: a distributed actor-learner over DDS" LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(RQF_NATIVE "Compile for this machine's SIMD (-march=native); off gives a portable x86-64-v2 build" ON)
option(RQF_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(RQF_BENCHMARKS "Build the benchmarks in tools/bench" ON)
option(RQF_TESTS "Build the tests" ON)
option(RQF_EXPORT "Build rqf-export (ONNX and NumPy export of a policy; needs libonnx-dev)" ON)
option(RQF_RENDER "Build rqf-render (offscreen videos of greedy episodes; needs libegl-dev and FFmpeg's libav*-dev)" ON)
option(RQF_OPENBLAS "Route Eigen's large matrix products to OpenBLAS (EIGEN_USE_BLAS); OFF uses Eigen's own kernels" ON)

# -Wno-(maybe-)uninitialized: GCC 12 reports false positives inside its own AVX-512 intrinsics headers
# when Eigen uses them. -Wno-restrict: GCC 12's false positive on std::string concatenation at -O3 (GCC bug
# 105651).
add_compile_options(-Wall -Wextra -Wno-unused-parameter -Wno-maybe-uninitialized -Wno-uninitialized -Wno-restrict)
if(RQF_NATIVE)
  add_compile_options(-march=native)
endif()
if(CMAKE_BUILD_TYPE STREQUAL "Release")
  add_compile_options(-O3)
endif()
if(RQF_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Threads REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
if(RQF_OPENBLAS)
  # Debian's OpenBLAS multiplies the paper's 256 x 256 layers at ~90% of this machine's FMA peak, Eigen's
  # own kernels at ~65% (docs/BENCHMARKS.md). Every translation unit must agree on EIGEN_USE_BLAS.
  set(BLA_VENDOR OpenBLAS)
  find_package(BLAS REQUIRED)
  add_compile_definitions(EIGEN_USE_BLAS RQF_HAVE_OPENBLAS)
endif()

# oneDNN 2.6 (libdnnl-dev, deploy/setup.sh): the learner's bf16 matrix products (common/learning/bf16_matmul.h).
# Found by path rather than by its CMake package, which would link OpenCL (its GPU runtime) into every program.
# It runs its parallel regions on OpenMP (libgomp), whose thread count rqf sets to 1 per calling thread.
find_path(DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp REQUIRED)
find_library(DNNL_LIBRARY dnnl REQUIRED)
find_package(OpenMP REQUIRED COMPONENTS CXX)

# Headers are included from the source root ("common/learning/mlp.h") and generated code from the build root
# ("idl/config.pb.h").
include_directories(${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})

if(RQF_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  include(${PROJECT_SOURCE_DIR}/cmake/RqfTesting.cmake)
endif()

# Each part of the architecture is its own folder; a folder joins the build once it has a CMakeLists.txt.
# tests/ only with RQF_TESTS (its rqf_add_test comes from cmake/RqfTesting.cmake, included above).
set(RQF_PARTS idl common actor learner tools)
if(RQF_TESTS)
  list(APPEND RQF_PARTS tests)
endif()
foreach(dir ${RQF_PARTS})
  if(EXISTS ${PROJECT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

include(${PROJECT_SOURCE_DIR}/cmake/RqfInstall.cmake)
