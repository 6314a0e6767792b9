#!/usr/bin/env bash
# Installs every Debian 12 package rqf needs to build, test, benchmark and report.
# Idempotent: packages already present are skipped, and apt is touched only when something is missing.
# Usage: deploy/setup.sh            (as root, or with sudo available)
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake pkg-config git
  # learning core; oneDNN for the learner's bf16 matrix products (learner.matmul_precision: BF16)
  libeigen3-dev libopenblas-dev libdnnl-dev
  # transport: Fast DDS 2.9, its code generator (Java) and CLI (discovery server, shm clean)
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools default-jre-headless
  # a second DDS implementation, for the interoperability test of the wire types
  cyclonedds-dev cyclonedds-tools
  # physics: MuJoCo 2.2. Its CMake package calls find_dependency(OpenGL), which needs the GL, OpenGL and GLX
  # development files, and its target needs qhull's headers
  libmujoco-dev libqhull-dev libgl-dev libopengl-dev libglx-dev
  # on-disk schemas, logging, command lines
  libprotobuf-dev protobuf-compiler libspdlog-dev libfmt-dev libcli11-dev
  # rqf-export: ONNX 1.12 (its protos on the same Protobuf 3.21, and its checker), zlib for .npz; the export
  # test checks the files with Python's onnx and PyTorch
  libonnx-dev zlib1g-dev python3-onnx
  # rqf-render: an OpenGL context without a display (EGL on Mesa's surfaceless platform, software llvmpipe)
  # and FFmpeg's libraries to encode H.264 / VP9 / GIF / PNG
  libegl-dev libegl-mesa0 libgl1-mesa-dri libavcodec-dev libavformat-dev libavutil-dev libswscale-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev
  # the PyTorch reference of the benchmark (with OpenBLAS), reports and plots
  python3 python3-torch python3-numpy python3-matplotlib libopenblas0-pthread
  # multi-host tests (namespaces, tc; nftables for packet loss where the kernel has no netem), the
  # discovery server (fastdds-tools, above), certificate tooling (make-pki.sh uses openssl and python3)
  iproute2 nftables openssl
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi

echo "setup: installing ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
