#!/usr/bin/env bash
# The screening ablation of RQF's stabilisers (docs/RESULTS.md, "Making RQF learn"): each variant is
# configs/screen-rqf.textproto with the --set overrides below, run in-process by rqf-train (or, with --mode dds,
# over DDS by rqf-launch: the learner and actor processes of the experiment), one at a time with
# 2 update threads (on 2 cores that beat two runs side by side: ~95 against 2 x 38 updates/s in the pilots),
# one seed, with OpenBLAS's kernel for the CPU (OPENBLAS_CORETYPE unset, as rqf-experiment does). A variant whose run directory is
# finished (DIR.done) is skipped, so the script can be run again after an interruption (an unfinished run starts over).
#
#   tools/experiment/run-screening.sh [--build build] [--root runs/screen] [--seed 1] [--parallel 1]
#                                     [--mode inprocess|dds] [--episodes N] [VARIANT...]
#
# A DDS run's directory is NAME-dds-seedK; --episodes sets total_training_episodes (the learning-strength
# screening, the str_* and iqf_str_* variants: --episodes 5000, the scaled schedule's first phase).
#
# Then: build/tools/report/rqf-ablation-table --run NAME=runs/screen/NAME-seed1 ... --out table.md, or for the
# strength screening build/tools/report/rqf-strength-table --run LABEL=DIR ... (stable fraction, return, speed)
set -euo pipefail
cd "$(dirname "$0")/../.."

build=build root=runs/screen seed=1 parallel=1 mode=inprocess episodes=
chosen=()
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build=$2; shift 2 ;;
    --root) root=$2; shift 2 ;;
    --seed) seed=$2; shift 2 ;;
    --parallel) parallel=$2; shift 2 ;;
    --mode) mode=$2; shift 2 ;;
    --episodes) episodes=$2; shift 2 ;;
    -h|--help) sed -n 2,16p "$0" | sed 's/^# \{0,1\}//'; exit 0 ;;
    -*) echo "run-screening: unknown flag $1" >&2; exit 2 ;;
    *) chosen+=("$1"); shift ;;
  esac
done

# name: the --set overrides (space-separated field=value) that make the variant.
declare -A variants=(
  [paper]=""
  [huber]="learner.loss=HUBER"
  [double]="learner.target=DOUBLE"
  [top1pct]="learner.target=TOP_FRACTION_MEAN"
  [gradclip10]="learner.max_gradient_norm=10"
  [rewardclip20]="learner.reward_clip=20"
  [invpow5]="exploration.epsilon_schedule=INVERSE_POWER exploration.inverse_power=5"
  [invnorm]="network.inverse_norm_scaling=true"
  [gamma095]="learner.gamma=0.95"
  [huber_double]="learner.loss=HUBER learner.target=DOUBLE"
  [huber_top1pct]="learner.loss=HUBER learner.target=TOP_FRACTION_MEAN"
  [huber_gradclip10]="learner.loss=HUBER learner.max_gradient_norm=10"
  [huber_double_gradclip10]="learner.loss=HUBER learner.target=DOUBLE learner.max_gradient_norm=10"
  [twinmin]="learner.target=TWIN_MIN"
  [huber_twinmin]="learner.loss=HUBER learner.target=TWIN_MIN"
  [huber_gamma095]="learner.loss=HUBER learner.gamma=0.95"
  [huber_lr3e5]="learner.loss=HUBER learner.learning_rate=0.00003"
  [huber_double_gamma095]="learner.loss=HUBER learner.target=DOUBLE learner.gamma=0.95"
  [iqf]="learner.algorithm=IQF"          # the reference: IQF in the same screening conditions
  [iqf_huber]="learner.algorithm=IQF learner.loss=HUBER"
  # The learning-strength screening (docs/RESULTS.md, "Learning strength"), run with --episodes 5000 (the scaled
  # schedule's first phase): every setting twice, RQF (name) and IQF (iqf_name), one factor at a time from
  # the best so far. r001 = learner.reward_scale 0.01 (a flip's -100 becomes a TD error of about 1).
  [str_stable]="learner.loss=HUBER learner.gamma=0.95"
  [iqf_str_stable]="learner.algorithm=IQF learner.loss=HUBER learner.gamma=0.95"
  [str_huber_r001]="learner.loss=HUBER learner.reward_scale=0.01"
  [iqf_str_huber_r001]="learner.algorithm=IQF learner.loss=HUBER learner.reward_scale=0.01"
  [str_huber_r01]="learner.loss=HUBER learner.reward_scale=0.1"
  [iqf_str_huber_r01]="learner.algorithm=IQF learner.loss=HUBER learner.reward_scale=0.1"
  [str_sq_r001]="learner.reward_scale=0.01"
  [iqf_str_sq_r001]="learner.algorithm=IQF learner.reward_scale=0.01"
  [str_c025]="learner.team_weight_mean=0.25"
  [str_c1]="learner.team_weight_mean=1"
  [str_huber_d10]="learner.loss=HUBER learner.huber_delta=10"
  [iqf_str_huber_d10]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10"
  [str_huber_d10_c1]="learner.loss=HUBER learner.huber_delta=10 learner.team_weight_mean=1"
  [str_huber_d10_c025]="learner.loss=HUBER learner.huber_delta=10 learner.team_weight_mean=0.25"
  [str_huber_c025]="learner.loss=HUBER learner.gamma=0.95 learner.team_weight_mean=0.25"
  [str_huber_d10_n3]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3"
  [str_huber_d10_c025_n3]="learner.loss=HUBER learner.huber_delta=10 learner.team_weight_mean=0.25 learner.n_step=3"
  [iqf_str_huber_d10_n3]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=3"
  [str_huber_r001_n3]="learner.loss=HUBER learner.reward_scale=0.01 learner.n_step=3"
  [iqf_str_huber_r001_n3]="learner.algorithm=IQF learner.loss=HUBER learner.reward_scale=0.01 learner.n_step=3"
  [str_huber_r001_g095]="learner.loss=HUBER learner.reward_scale=0.01 learner.gamma=0.95"
  [iqf_str_huber_r001_g095]="learner.algorithm=IQF learner.loss=HUBER learner.reward_scale=0.01 learner.gamma=0.95"
  [str_huber_r001_tau005]="learner.loss=HUBER learner.reward_scale=0.01 learner.tau=0.005"
  [iqf_str_huber_r001_tau005]="learner.algorithm=IQF learner.loss=HUBER learner.reward_scale=0.01 learner.tau=0.005"
  [str_huber_r001_lr1e3]="learner.loss=HUBER learner.reward_scale=0.01 learner.learning_rate=0.001"
  [iqf_str_huber_r001_lr1e3]="learner.algorithm=IQF learner.loss=HUBER learner.reward_scale=0.01 learner.learning_rate=0.001"
  # Stage (b): the best settings again, seeds 1-3, each with a 1,000-episode greedy final test at episode 5,000
  # (issue 20's targets: stable fraction >= 0.87, return >= +150), and the levers screened after stage (a).
  [strb_d10_n3]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 evaluation.final_test_episodes=1000"
  [iqf_strb_d10_n3]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 evaluation.final_test_episodes=1000"
  # issue 21's learning equivalence: strb_d10_n3 with bf16 products (learner.matmul_precision), seeds 1-3.
  [strb_d10_n3_bf16]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 evaluation.final_test_episodes=1000 learner.matmul_precision=BF16"
  [strb_d10]="learner.loss=HUBER learner.huber_delta=10 evaluation.final_test_episodes=1000"
  [iqf_strb_d10]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 evaluation.final_test_episodes=1000"
  [str_d10_n3_obsnorm]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 network.observation_normalization=true"
  [iqf_str_d10_n3_obsnorm]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 network.observation_normalization=true"
  [str_d10_n5]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=5"
  [iqf_str_d10_n5]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=5"
  [str_d10_n3_g095]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.gamma=0.95"
  [iqf_str_d10_n3_g095]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.gamma=0.95"
  [str_d10_n3_tau005]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.tau=0.005"
  [iqf_str_d10_n3_tau005]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.tau=0.005"
  [str_d10_n3_upd5]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.env_steps_per_update=5"
  [iqf_str_d10_n3_upd5]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.env_steps_per_update=5"
  # The agents' share loss beside the team's (learner.share_loss_weight): RQF only (IQF is unchanged by it).
  [str_d10_n3_share1]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.share_loss_weight=1"
  [str_d10_n3_share025]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.share_loss_weight=0.25"
  [str_d10_n3_lr3e5]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.learning_rate=0.00003"
  [iqf_str_d10_n3_lr3e5]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.learning_rate=0.00003"
  [str_d10_n3_lr3e4]="learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.learning_rate=0.0003"
  [iqf_str_d10_n3_lr3e4]="learner.algorithm=IQF learner.loss=HUBER learner.huber_delta=10 learner.n_step=3 learner.learning_rate=0.0003"
  [str_huber_r001_upd5]="learner.loss=HUBER learner.reward_scale=0.01 learner.env_steps_per_update=5"
  [iqf_str_huber_r001_upd5]="learner.algorithm=IQF learner.loss=HUBER learner.reward_scale=0.01 learner.env_steps_per_update=5"
)
order=(paper huber double top1pct gradclip10 rewardclip20 invpow5 twinmin invnorm gamma095 huber_double huber_top1pct
       huber_gradclip10 huber_double_gradclip10 huber_twinmin huber_gamma095 huber_lr3e5 huber_double_gamma095 iqf
       iqf_huber)
[ ${#chosen[@]} -gt 0 ] && order=("${chosen[@]}")

case "$mode" in
  inprocess) runner="$build/tools/train/rqf-train" suffix="" ;;
  dds) runner="$build/tools/launch/rqf-launch" suffix="-dds" ;;
  *) echo "run-screening: --mode $mode: inprocess or dds" >&2; exit 2 ;;
esac
[ -x "$runner" ] || { echo "run-screening: $runner not built" >&2; exit 2; }
mkdir -p "$root"
threads=$(( $(nproc) / parallel )); [ "$threads" -ge 1 ] || threads=1
unset OPENBLAS_CORETYPE OPENBLAS_L2_SIZE

run_variant() {
  local name=$1 dir="$root/$1$suffix-seed$seed" slot=$2
  if [ -f "$dir.done" ]; then
    echo "run-screening: $name: complete, skipped"
    return 0
  fi
  rm -rf "$dir"
  local sets=(--set "run.seed=$seed" --set "run.name=$name$suffix-seed$seed")
  [ -n "$episodes" ] && sets+=(--set "total_training_episodes=$episodes")
  # Parallel DDS runs each get their own domain, so that no run hears another.
  [ "$mode" = dds ] && sets+=(--set "transport.domain_id=$((50 + slot))")
  local extra=(); [ "$mode" = dds ] && extra=(--no-progress)
  for s in ${variants[$name]}; do sets+=(--set "$s"); done
  echo "run-screening: $name: started ($(date +%H:%M:%S))"
  local start=$SECONDS
  # The runner's log (rqf-train's with its progress line and ETA) goes to DIR.out; DIR.done marks a finished run.
  if "$runner" --config configs/screen-rqf.textproto "${sets[@]}" --run-dir "$dir" --update-threads "$threads" \
      "${extra[@]}" > "$dir.out" 2>&1; then
    touch "$dir.done"
    echo "run-screening: $name: done in $(( (SECONDS - start) / 60 )) min"
  else
    echo "run-screening: $name: FAILED (rc $?), see $dir.out"
  fi
}

for name in "${order[@]}"; do
  [ -n "${variants[$name]+x}" ] || { echo "run-screening: unknown variant $name (${!variants[*]})" >&2; exit 2; }
done
running=0 slot=0
for name in "${order[@]}"; do
  run_variant "$name" "$slot" &
  slot=$(( (slot + 1) % 50 ))
  running=$((running + 1))
  if [ "$running" -ge "$parallel" ]; then wait -n || true; running=$((running - 1)); fi
done
wait
