#!/usr/bin/env bash
# Every build option of the top-level CMakeLists.txt must leave a project that configures: each option is
# turned to its non-default value alone (RQF_TESTS=OFF once failed: a test folder called rqf_add_test, which
# only exists with tests on), in a fresh build folder, configure only (no compile).
#
#   configure_options_test.sh SOURCE_DIR
set -euo pipefail
source_dir=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
failed=0
for option in RQF_TESTS=OFF RQF_BENCHMARKS=OFF RQF_OPENBLAS=OFF RQF_NATIVE=OFF RQF_EXPORT=OFF RQF_RENDER=OFF; do
  dir="$work/${option%%=*}"
  if cmake -S "$source_dir" -B "$dir" -DCMAKE_BUILD_TYPE=Release "-D$option" > "$dir.log" 2>&1; then
    echo "configure -D$option: ok"
  else
    echo "configure -D$option: FAILED"
    sed 's/^/    /' "$dir.log" | grep -v '^    --' | head -40
    failed=1
  fi
done
# With tests off no test is defined: the build folder has no CTest file of the tests.
if [ -e "$work/RQF_TESTS/tests" ]; then
  echo "configure -DRQF_TESTS=OFF: the tests folder was configured anyway"
  failed=1
fi
exit "$failed"
