#!/bin/bash
# --help of rqf-train and of the benchmarks shows each option's default (issue 22, item 16): CLI11 prints
# "=VALUE" after an option's type only for options that capture their default.
# Usage: help_defaults_test.sh RQF_TRAIN [RQF_BENCH_ENV RQF_BENCH_LEARNER RQF_BENCH_SYSTEM]
set -u
failures=0
expect() {  # BINARY PATTERN: the binary's --help exits 0 and has a line matching PATTERN (grep -E)
  local help
  help=$("$1" --help 2>&1)
  local rc=$?
  if [[ $rc -ne 0 ]]; then
    echo "FAIL: $1 --help exited $rc"; failures=$((failures + 1)); return
  fi
  if ! grep -Eq -- "$2" <<<"$help"; then
    echo "FAIL: $(basename "$1") --help has no line matching '$2':"; echo "$help"; failures=$((failures + 1))
  fi
}
expect "$1" '--log-level TEXT:\{[a-z,]+\}=info'
expect "$1" '--time-limit INT:NONNEGATIVE=0'
expect "$1" '--update-threads INT:INT in \[1 - 64\]=[0-9]+'
if [[ $# -ge 4 ]]; then
  expect "$2" '--steps INT:POSITIVE=[0-9]+'
  expect "$2" '--seed UINT=[0-9]+'
  expect "$3" '--batch INT:POSITIVE=512'
  expect "$3" '--threads INT:NONNEGATIVE=0'
  expect "$4" '--episodes INT:INT in \[50 - 1000000\]=[0-9]+'
fi
[[ $failures -eq 0 ]] && echo "ok: defaults shown"
exit $((failures > 0))
