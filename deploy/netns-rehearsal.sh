#!/usr/bin/env bash
# Rehearses a multi-host run on one machine: three network namespaces joined by veth pairs to a bridge
# (L: learner and discovery server at 10.78.0.1; A: train actor 0 and eval actor 0 at 10.78.0.2; B: train
# actor 1 at 10.78.0.3), every process on UDP only. Prints each process's final JSON line and a summary
# (env steps, transitions/s over the whole run and steady from the first transitions on, weights latency
# p50/p99 at the remote train actors), so it doubles as the cross-namespace benchmark. Needs root. The namespaces are deleted on every exit.
#
# Usage: deploy/netns-rehearsal.sh --build DIR [--config FILE] [--set PATH=VALUE]... [--secure | --plain-tcp]
#                                  [--profile P] [--loss PERCENT] [--timeout S] [--keep DIR]
#   --build DIR    the build directory holding learner/rqf-learner and actor/rqf-actor
#   --config FILE  the run config (default configs/smoke.textproto)
#   --set P=V      a config override, given to the learner and every actor alike
#   --secure       DDS-Security: deploy/security/make-pki.sh makes the PKI and every process uses its
#                  role's profile (simple discovery with the learner as initial peer, no discovery server)
#   --secure-transport T  tcp (make-pki.sh's default) or udp: the secure profiles' transport
#   --secure-max-message-size B  the secure profiles' UDP maxMessageSize (make-pki.sh --max-message-size)
#   --plain-tcp    TCP without security: the profiles make-pki.sh --transport tcp writes, with their security
#                  properties taken out (the learner listens, the actors connect; no discovery server)
#   --profile P    the DDS profile of the non-secure UDP run (default multihost; a name or an XML path)
#   --loss N       N % random loss each way on the actor links (tc netem, else nftables)
#   --timeout S    give up after S seconds (default 600)
#   --keep DIR     write the run directory, logs and PKI under DIR (default: a temporary folder, removed)
set -euo pipefail

here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/.." && pwd)"
build=""
config="$src/configs/smoke.textproto"
sets=()
secure=0
plain_tcp=0
secure_mms=()
profile=multihost
loss=0
timeout_s=600
keep=""
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="${2:?}"; shift 2 ;;
    --config) config="${2:?}"; shift 2 ;;
    --set) sets+=(--set "${2:?}"); shift 2 ;;
    --secure) secure=1; shift ;;
    --plain-tcp) plain_tcp=1; shift ;;
    --secure-max-message-size) secure_mms+=(--max-message-size "${2:?}"); shift 2 ;;
    --secure-transport) secure_mms+=(--transport "${2:?}"); shift 2 ;;
    --profile) profile="${2:?}"; shift 2 ;;
    --loss) loss="${2:?}"; shift 2 ;;
    --timeout) timeout_s="${2:?}"; shift 2 ;;
    --keep) keep="${2:?}"; shift 2 ;;
    -h|--help) sed -n '2,20p' "$0"; exit 0 ;;
    *) echo "netns-rehearsal: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "$build" ] || { echo "netns-rehearsal: --build DIR is required" >&2; exit 2; }
learner_bin="$build/learner/rqf-learner"
actor_bin="$build/actor/rqf-actor"
for b in "$learner_bin" "$actor_bin"; do [ -x "$b" ] || { echo "netns-rehearsal: no executable $b" >&2; exit 2; }; done
[ "$(id -u)" -eq 0 ] || { echo "netns-rehearsal: needs root (ip netns)" >&2; exit 1; }
[[ "$loss" =~ ^[0-9]+$ ]] && [ "$loss" -le 100 ] || { echo "netns-rehearsal: --loss must be 0..100" >&2; exit 2; }

if [ -n "$keep" ]; then mkdir -p "$keep"; work="$(cd "$keep" && pwd)"; else work="$(mktemp -d)"; fi
stem="rqfnr$$"
L="${stem}L" A="${stem}A" B="${stem}B"
pids=()
cleanup() {
  local p
  for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done
  wait 2>/dev/null || true
  for ns in "$L" "$A" "$B"; do ip netns delete "$ns" 2>/dev/null || true; done
  [ -n "$keep" ] || rm -rf "$work"
}
trap cleanup EXIT

for ns in "$L" "$A" "$B"; do ip netns add "$ns"; ip -n "$ns" link set lo up; done
ip -n "$L" link add br0 type bridge
ip -n "$L" addr add 10.78.0.1/24 dev br0
ip -n "$L" link set br0 up
attach() {  # namespace bridge-port address
  ip -n "$L" link add "$2" type veth peer name eth0 netns "$1"
  ip -n "$L" link set "$2" master br0 up
  ip -n "$1" addr add "$3/24" dev eth0
  ip -n "$1" link set eth0 up
}
attach "$A" pa 10.78.0.2
attach "$B" pb 10.78.0.3
if [ "$loss" -gt 0 ]; then
  if ip netns exec "$A" tc qdisc add dev eth0 root netem loss "$loss%" 2>/dev/null; then
    ip netns exec "$B" tc qdisc add dev eth0 root netem loss "$loss%"
    ip netns exec "$L" tc qdisc add dev pa root netem loss "$loss%"
    ip netns exec "$L" tc qdisc add dev pb root netem loss "$loss%"
    echo "netns-rehearsal: $loss % loss with tc netem"
  else
    for ns in "$A" "$B"; do
      ip netns exec "$ns" nft -f - <<EOF
table netdev rqf_loss {
  chain in { type filter hook ingress device "eth0" priority 0; policy accept; numgen random mod 100 < $loss counter drop; }
  chain out { type filter hook egress device "eth0" priority 0; policy accept; numgen random mod 100 < $loss counter drop; }
}
EOF
    done
    echo "netns-rehearsal: $loss % frame loss with nftables netdev hooks (no sch_netem in this kernel)"
  fi
fi

common=(--config "$config" "${sets[@]}" --dds-prefix rqf_rehearsal/)
if [ "$secure" -eq 1 ] && [ "$plain_tcp" -eq 1 ]; then
  echo "netns-rehearsal: --secure and --plain-tcp exclude each other" >&2; exit 2
fi
if [ "$secure" -eq 1 ]; then
  "$here/security/make-pki.sh" "$work/pki" --learner-host 10.78.0.1 "${secure_mms[@]}" >/dev/null
  learner_dds=(--dds-profile "$work/pki/learner.xml")
  actor_dds=(--dds-profile "$work/pki/actor.xml")
elif [ "$plain_tcp" -eq 1 ]; then
  "$here/security/make-pki.sh" "$work/pki" --learner-host 10.78.0.1 --transport tcp >/dev/null
  mkdir -p "$work/tcp"
  for role in learner actor; do  # the same transport, peers and QoS; no <propertiesPolicy> (no security plugins)
    sed '/<propertiesPolicy>/,/<\/propertiesPolicy>/d' "$work/pki/$role.xml" > "$work/tcp/$role.xml"
  done
  learner_dds=(--dds-profile "$work/tcp/learner.xml")
  actor_dds=(--dds-profile "$work/tcp/actor.xml")
else
  ip netns exec "$L" "$here/run-discovery-server.sh" --listen 10.78.0.1 --port 11811 >"$work/discovery.out" 2>&1 &
  pids+=($!)
  sleep 1
  flags=(--dds-profile "$profile" --dds-profiles-dir "$here/profiles" --discovery-server 10.78.0.1:11811)
  learner_dds=("${flags[@]}")
  actor_dds=("${flags[@]}")
fi

start=$(date +%s.%N)
# Both train actors join before training starts (a lossy link can slow one's discovery past a short run).
ip netns exec "$L" "$learner_bin" "${common[@]}" "${learner_dds[@]}" --run-dir "$work/run" --wait-for-train-actors 2 \
  >"$work/learner.out" 2>"$work/learner.err" &
learner_pid=$!
pids+=("$learner_pid")
run_actor() {  # namespace role index
  ip netns exec "$1" "$actor_bin" "${common[@]}" "${actor_dds[@]}" --role "$2" --index "$3" --wait-for-learner-s 60 \
    >"$work/actor-$2-$3.out" 2>"$work/actor-$2-$3.err" &
  pids+=($!)
  actor_pids+=($!)
}
actor_pids=()
run_actor "$A" eval 0
run_actor "$A" train 0
run_actor "$B" train 1

deadline=$(( $(date +%s) + timeout_s ))
while kill -0 "$learner_pid" 2>/dev/null; do
  if [ "$(date +%s)" -ge "$deadline" ]; then echo "netns-rehearsal: no end within $timeout_s s" >&2; exit 1; fi
  sleep 0.2
done
wait "$learner_pid" || { echo "netns-rehearsal: the learner failed (see $work/learner.err)" >&2; exit 1; }
end=$(date +%s.%N)
# The actors see the learner's stop, print their final lines and exit: wait for them, bounded.
actors_deadline=$(( $(date +%s) + 60 ))
for p in "${actor_pids[@]}"; do
  while kill -0 "$p" 2>/dev/null && [ "$(date +%s)" -lt "$actors_deadline" ]; do sleep 0.2; done
done
for a in train-0 train-1 eval-0; do
  grep -q '^{"event":"final"' "$work/actor-$a.out" || {
    echo "netns-rehearsal: actor $a printed no final line within 60 s of the learner's end (see $work/actor-$a.err)" >&2
    exit 1
  }
done

final() { grep -h '^{"event":"final"' "$1" | tail -1; }
field() { sed -n "s/.*\"$2\":\([-0-9.e]*\).*/\1/p" <<<"$1"; }
lf="$(final "$work/learner.out")"
echo "learner: $lf"
sent=0
for a in train-0 train-1 eval-0; do
  af="$(final "$work/actor-$a.out")"
  echo "actor $a: $af"
  s="$(field "$af" steps_sent)"; sent=$(( sent + ${s:-0} ))
done
t0="$(final "$work/actor-train-0.out")" t1="$(final "$work/actor-train-1.out")"
env_steps="$(field "$lf" env_steps)"
seconds="$(awk -v a="$start" -v b="$end" 'BEGIN { printf "%.3f", b - a }')"
printf 'summary: secure=%d plain_tcp=%d loss=%d%% learner env_steps=%s actors steps_sent=%s rejected_total=%s run %.1f s, %.0f transitions/s;\n' \
  "$secure" "$plain_tcp" "$loss" "$env_steps" "$sent" "$(field "$lf" rejected_total)" "$seconds" "$(awk -v n="$env_steps" -v s="$seconds" 'BEGIN { print n / s }')"
printf '         from the learner start to the first transitions %s s; steady %.0f transitions/s (env steps over the %s s after them)\n' \
  "$(field "$lf" first_batch_s)" "$(awk -v n="$env_steps" -v s="$(field "$lf" streaming_s)" 'BEGIN { print (s > 0 ? n / s : 0) }')" \
  "$(field "$lf" streaming_s)"
printf '         weights latency p50/p99 ms: train-0 (A) %s / %s, train-1 (B) %s / %s\n' \
  "$(field "$t0" weights_latency_ms_p50)" "$(field "$t0" weights_latency_ms_p99)" \
  "$(field "$t1" weights_latency_ms_p50)" "$(field "$t1" weights_latency_ms_p99)"
printf '         longest time without new weights ms: train-0 (A) %s, train-1 (B) %s; transitions lost (sent - inserted) %s\n' \
  "$(field "$t0" weights_gap_ms_max)" "$(field "$t1" weights_gap_ms_max)" "$(( sent - ${env_steps:-0} ))"
[ "$env_steps" = "$sent" ] || { echo "netns-rehearsal: the learner's env steps differ from what the actors sent" >&2; exit 1; }
