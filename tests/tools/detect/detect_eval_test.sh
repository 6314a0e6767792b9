#!/usr/bin/env bash
# rqf-detect-eval end to end on a real checkpoint: a smoke run's (rqf-train, ~2 s), a few episodes per case; the
# table and the JSON line come out with every mode, and usage errors exit 2.
#
#   detect_eval_test.sh BUILD_DIR SOURCE_DIR
set -euo pipefail
build=$1 source=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$build/tools/train/rqf-train" --config "$source/configs/smoke.textproto" --run-dir "$work/run" --no-progress \
  --log-level warn > "$work/train.log" 2>&1 || { cat "$work/train.log"; exit 1; }
"$build/tools/detect/rqf-detect-eval" --run-dir "$work/run" --before 4 --after 3 --healthy 5 > "$work/eval.out"
json=$(tail -1 "$work/eval.out")
for key in '"tool": "detect-eval"' '"zero_action"' '"locked_joint"' '"inverted"' '"noisy:0.3"' \
           '"healthy_episodes": 69' '"false_alarms_per_10000"'; do
  grep -qF "$key" <<< "$json" || { echo "missing $key in: $json"; exit 1; }
done
grep -q '^mode .*detected .*right leg' "$work/eval.out" || { cat "$work/eval.out"; exit 1; }
echo "rqf-detect-eval measured 16 cases and a healthy run"
rc=0; "$build/tools/detect/rqf-detect-eval" > /dev/null 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "no checkpoint given: exit $rc, expected 2"; exit 1; }
rc=0; "$build/tools/detect/rqf-detect-eval" --checkpoint "$work/none.binpb" > /dev/null 2>&1 || rc=$?
[ "$rc" -ne 0 ] || { echo "a missing checkpoint: exit 0"; exit 1; }
echo "usage errors exit 2, a missing checkpoint fails"
