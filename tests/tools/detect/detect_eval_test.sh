#!/usr/bin/env bash
# rqf-detect-eval end to end on a real checkpoint: a smoke run's (rqf-train, ~2 s), a few episodes per case; the
# table and the JSON line come out with every mode, and usage errors exit 2. --transitions writes every
# transition of every case to its end, and tools/detect/response_error.py reads that file.
#
#   detect_eval_test.sh BUILD_DIR SOURCE_DIR [PYTHON]
set -euo pipefail
build=$1 source=$2 python=${3:-/usr/bin/python3}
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
help=$("$build/tools/detect/rqf-detect-eval" --help)
for text in 'checkpoints/ckpt-*.binpb' '--log-level' '1000000]=400' '10000000]=10000'; do
  grep -qF -- "$text" <<< "$help" || { echo "--help lacks '$text':"; echo "$help"; exit 1; }
done
! grep -qF '*.pb)' <<< "$help" || { echo "--help names *.pb files (they are .binpb): $help"; exit 1; }
echo "--help names the .binpb checkpoints, --log-level and the defaults"

# The transitions: a header, then 4 rows per env step of every episode (healthy and broken), each case to its end.
"$build/tools/detect/rqf-detect-eval" --run-dir "$work/run" --modes noisy:0.3 --before 30 --after 5 --healthy 0 \
  --transitions "$work/t.csv" --log-level warn > "$work/eval2.out" 2> "$work/eval2.err"
! grep -q 'wrote every transition' "$work/eval2.err" || { echo "--log-level warn still logs info lines"; exit 1; }
header=$(head -1 "$work/t.csv")
[[ "$header" == case,mode,broken_agent,episode,step,agent,broken,action_hip,action_ankle,next_hip_velocity,next_ankle_velocity,obs_0,*,obs_41 ]] \
  || { echo "unexpected header: $header"; exit 1; }
for leg in 0 1 2 3; do
  last=$(awk -F, -v c="noisy:0.3/$leg" '$1 == c { e = $4 } END { print e }' "$work/t.csv")
  [ "$last" = 34 ] || { echo "case noisy:0.3/$leg ends at episode '$last', expected 34"; exit 1; }
  broken=$(awk -F, -v c="noisy:0.3/$leg" '$1 == c && $7 == 1 && ($4 < 30 || $6 != '"$leg"') { n++ } END { print n + 0 }' "$work/t.csv")
  [ "$broken" = 0 ] || { echo "case noisy:0.3/$leg: $broken rows marked broken outside the broken leg's episodes"; exit 1; }
done
"$python" "$source/tools/detect/response_error.py" "$work/t.csv" --before 30 --skip 0 > "$work/response.out"
[ "$(grep -c 'after the break: max-joint ratio peak' "$work/response.out")" = 4 ] || { cat "$work/response.out"; exit 1; }
grep -q '^healthy legs' "$work/response.out" || { cat "$work/response.out"; exit 1; }
echo "id,x" > "$work/foreign.csv"
rc=0; "$python" "$source/tools/detect/response_error.py" "$work/foreign.csv" > /dev/null 2>&1 || rc=$?
[ "$rc" -eq 2 ] || { echo "response_error.py on a foreign CSV: exit $rc, expected 2"; exit 1; }
echo "the transitions file has every case to its end, and response_error.py reads it"
