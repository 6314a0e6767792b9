#!/usr/bin/env bash
# Runs the PyTorch reference of one RQF / IQF update (torch_reference.py, beside this script) in the fastest
# configuration measured correct on this machine, and prints its lines; the LAST line is one JSON object.
#
# Usage: tools/bench/run_torch_reference.sh [--updates N] [--algo rqf|iqf|both] [--warmup N]
#          [--blas openblas-pthread|openblas-openmp|reference] [--coretype NAME] [--blas-threads N|auto]
#          [--torch-threads N] [--formulation NAME] [any other torch_reference.py option, e.g. --verify]
#
# Debian's python3-torch 1.13 calls whatever libblas.so.3 the loader finds. This script picks the BLAS for this
# process alone by putting its directory first in LD_LIBRARY_PATH (the system's alternatives stay as they are)
# and OpenBLAS's kernel with OPENBLAS_CORETYPE. The defaults below are the fastest correct configuration of
# the sweep (`tools/bench/run_torch_reference.sh --sweep`, table in docs/BENCHMARKS.md); every run re-checks
# that the chosen kernel multiplies correctly (torch_reference.py exits 3 otherwise) and then falls back to the
# kernel the machine's environment names.
#
# Environment overrides: RQF_TORCH_PYTHON (default /usr/bin/python3: Debian's torch lives in the system Python,
# not in a pyenv/venv one), RQF_TORCH_BLAS, RQF_TORCH_CORETYPE, RQF_TORCH_BLAS_THREADS, RQF_TORCH_THREADS,
# RQF_TORCH_FORMULATION.
# Exit status: 0 ok, 2 torch not importable or bad arguments, 3 no correct BLAS kernel, 4 --verify failed.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
libdir=/usr/lib/x86_64-linux-gnu

# Why these defaults (medians measured here, one thread each, process CPU ms per RQF update): the AVX-512 sgemm
# kernels (Cooperlake = OpenBLAS's own choice for this CPU, SkylakeX the same sgemm) ~24 vs Haswell/Zen ~36 and
# the reference BLAS ~460, all of them correct; the agents stacked into baddbmm ~24 vs 4 nn.Sequential ~27;
# torch intra-op threads 2 never beat 1 (quiet machine, 2 OpenBLAS threads: 20.7 vs 17.8 ms wall) and, with
# other jobs on the 2 cores, OpenMP's spinning made it 5-20x slower.
python="${RQF_TORCH_PYTHON:-/usr/bin/python3}"
blas="${RQF_TORCH_BLAS:-openblas-pthread}"
coretype="${RQF_TORCH_CORETYPE:-Cooperlake}"
blas_threads="${RQF_TORCH_BLAS_THREADS:-auto}"
torch_threads="${RQF_TORCH_THREADS:-1}"
formulation="${RQF_TORCH_FORMULATION:-batched-foreach}"
fallback_coretype="${OPENBLAS_CORETYPE:-Haswell}"  # what this machine's environment trusts

die() {
  echo "run_torch_reference: $*" >&2
  exit 2
}

passthrough=()
while [ $# -gt 0 ]; do
  case "$1" in
    --blas) [ $# -ge 2 ] || die "--blas needs a value"; blas="$2"; shift 2 ;;
    --coretype) [ $# -ge 2 ] || die "--coretype needs a value"; coretype="$2"; shift 2 ;;
    --blas-threads) [ $# -ge 2 ] || die "--blas-threads needs a value"; blas_threads="$2"; shift 2 ;;
    --torch-threads) [ $# -ge 2 ] || die "--torch-threads needs a value"; torch_threads="$2"; shift 2 ;;
    --formulation) [ $# -ge 2 ] || die "--formulation needs a value"; formulation="$2"; shift 2 ;;
    -h|--help) sed -n '2,19p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//'; exit 0 ;;
    *) passthrough+=("$1"); shift ;;
  esac
done

idle_centicores() {  # hundredths of a core idle over the last second, from /proc/stat (idle + iowait jiffies)
  local a b total=0 i
  read -r -a a < /proc/stat
  sleep 1
  read -r -a b < /proc/stat
  for i in 1 2 3 4 5 6 7 8; do total=$((total + b[i] - a[i])); done
  echo $(( (b[4] + b[5] - a[4] - a[5]) * $(nproc) * 100 / (total > 0 ? total : 1) ))
}

# auto: a second OpenBLAS thread gains ~30% when the other core is free (17.8 vs 25.3 ms) but loses, sometimes
# 3x, when other jobs hold it; so take 2 threads only when at least 1.5 cores were idle over the last second.
blas_threads_why="given"
if [ "$blas_threads" = auto ]; then
  idle="$(idle_centicores)"
  if [ "$idle" -ge 150 ]; then blas_threads=2; else blas_threads=1; fi
  blas_threads_why="$(printf 'auto: %d.%02d cores idle' $((idle / 100)) $((idle % 100)))"
fi
[[ "$blas_threads" =~ ^[1-9][0-9]*$ ]] || die "--blas-threads must be a positive integer or auto, got '$blas_threads'"
[[ "$torch_threads" =~ ^[1-9][0-9]*$ ]] || die "--torch-threads must be a positive integer, got '$torch_threads'"

command -v "$python" > /dev/null 2>&1 || die "no Python interpreter at '$python' (set RQF_TORCH_PYTHON)"
if ! err="$("$python" -c 'import torch, numpy' 2>&1)"; then
  die "torch is not importable by $python: ${err##*$'\n'}
  Install Debian's python3-torch and python3-numpy (deploy/setup.sh), or point RQF_TORCH_PYTHON at a Python that has them."
fi

case "$blas" in
  reference) blas_path="$libdir/blas:$libdir/lapack" ;;  # both, or OpenBLAS's liblapack pulls OpenBLAS back in
  openblas-pthread|openblas-openmp|openblas-serial) blas_path="$libdir/$blas" ;;
  *) die "unknown --blas '$blas' (openblas-pthread, openblas-openmp, openblas-serial or reference)" ;;
esac
if [ ! -e "${blas_path%%:*}/libblas.so.3" ]; then
  if [ "$blas" = openblas-pthread ]; then
    die "$libdir/openblas-pthread/libblas.so.3 is missing: install libopenblas0-pthread (deploy/setup.sh)"
  fi
  echo "run_torch_reference: ${blas_path%%:*} is not installed; using openblas-pthread" >&2
  blas=openblas-pthread
  blas_path="$libdir/openblas-pthread"
fi

run() {  # run CORETYPE: torch_reference.py under the chosen BLAS
  LD_LIBRARY_PATH="$blas_path${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
    OPENBLAS_CORETYPE="$1" OPENBLAS_NUM_THREADS="$blas_threads" OMP_NUM_THREADS="$blas_threads" \
    "$python" "$here/torch_reference.py" --threads "$torch_threads" --formulation "$formulation" \
    --config-note "OpenBLAS threads $blas_threads_why" \
    ${passthrough[@]+"${passthrough[@]}"}
}

echo "run_torch_reference: blas=$blas OPENBLAS_CORETYPE=$coretype OpenBLAS threads=$blas_threads ($blas_threads_why)" \
  "torch threads=$torch_threads formulation=$formulation"
status=0
run "$coretype" || status=$?
if [ "$status" -eq 3 ] && [ "$blas" != reference ] && [ "$coretype" != "$fallback_coretype" ]; then
  echo "run_torch_reference: OpenBLAS core $coretype computed wrong results here; falling back to" \
    "OPENBLAS_CORETYPE=$fallback_coretype"
  status=0
  run "$fallback_coretype" || status=$?
fi
exit "$status"
