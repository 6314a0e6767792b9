#!/bin/bash
# Every C++ program refuses a misspelt --log-level as a usage error (exit 2, naming the flag) instead of running
# with spdlog's "off" for a name it does not know; and rqf-train's --help shows no "=[]" default for --set.
# Usage: log_level_test.sh RQF_TRAIN BINARY...
set -u
failures=0
for binary in "$@"; do
  out=$("$binary" --log-level loud 2>&1)
  rc=$?
  if [[ $rc -ne 2 ]]; then
    echo "FAIL: $(basename "$binary") --log-level loud exited $rc, not 2:"; echo "$out" | tail -3
    failures=$((failures + 1))
  elif ! grep -q -- "--log-level" <<<"$out"; then
    echo "FAIL: $(basename "$binary") --log-level loud did not name the flag:"; echo "$out" | tail -3
    failures=$((failures + 1))
  fi
done
if "$1" --help 2>&1 | grep -q -- "FIELD=VALUE=\[\]"; then
  echo "FAIL: $(basename "$1") --help shows --set FIELD=VALUE=[]"; failures=$((failures + 1))
fi
[[ $failures -eq 0 ]] && echo "ok: $# programs refuse a misspelt level"
exit $((failures > 0))
