#!/usr/bin/env bash
# The transports across hosts under loss, one deploy/netns-rehearsal.sh run per row and repetition (the smoke
# config with the paper's network, learner and actors in three network namespaces), interleaved so that a drift of
# the machine spreads over every row. Prints, per row, the median and range over its repetitions of: transitions/s
# over the whole run (learner start to its end) and steady (from its first transitions on), the train actors'
# weights latency p50 / p99, the longest time an actor went without new weights, and transitions lost (sent -
# inserted); then one JSON line per row. Needs root (network namespaces). ~15 s per run on 2 cores.
#
# Usage: tools/bench/bench_secure_transport.sh --build DIR [--reps N] [--out DIR] [--rows "udp-0 stcp-10 ..."]
#   rows: {udp, stcp (DDS-Security over TCP), ptcp (TCP without security), sudp (DDS-Security over UDP)}-{loss %}
#   default: udp-0 udp-2 udp-10 stcp-0 stcp-2 stcp-10 ptcp-0 ptcp-10 sudp-0 sudp-10
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
src="$(cd "$here/../.." && pwd)"
build="" reps=5 out="" timeout_s=180
rows="udp-0 udp-2 udp-10 stcp-0 stcp-2 stcp-10 ptcp-0 ptcp-10 sudp-0 sudp-10"
while [ $# -gt 0 ]; do
  case "$1" in
    --build) build="${2:?}"; shift 2 ;;
    --reps) reps="${2:?}"; shift 2 ;;
    --out) out="${2:?}"; shift 2 ;;
    --rows) rows="${2:?}"; shift 2 ;;
    --timeout) timeout_s="${2:?}"; shift 2 ;;
    -h|--help) sed -n '2,13p' "$0"; exit 0 ;;
    *) echo "bench_secure_transport: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[ -n "$build" ] || { echo "bench_secure_transport: --build DIR is required" >&2; exit 2; }
[[ "$reps" =~ ^[1-9][0-9]*$ ]] || { echo "bench_secure_transport: --reps must be a positive integer" >&2; exit 2; }
if [ -z "$out" ]; then out="$(mktemp -d)"; trap 'rm -rf "$out"' EXIT; else mkdir -p "$out"; fi

flags_for() {  # row -> rehearsal flags
  local kind=${1%-*} loss=${1##*-}
  case "$kind" in
    udp) echo "--loss $loss" ;;
    stcp) echo "--secure --secure-transport tcp --loss $loss" ;;
    ptcp) echo "--plain-tcp --loss $loss" ;;
    sudp) echo "--secure --secure-transport udp --loss $loss" ;;
    *) echo "bench_secure_transport: unknown row '$1'" >&2; exit 2 ;;
  esac
}
for row in $rows; do flags_for "$row" > /dev/null; done

cpu="$(sed -n 's/^model name[[:space:]]*: //p' /proc/cpuinfo | head -1)"
isa=AVX2; grep -qw avx512f /proc/cpuinfo && isa=AVX-512; grep -qw avx512_bf16 /proc/cpuinfo && isa=AVX-512-BF16
echo "bench_secure_transport: $reps repetition(s) of: $rows; CPU $cpu ($isa), $(nproc) cores"
for rep in $(seq 1 "$reps"); do
  for row in $rows; do
    log="$out/$row-$rep.log"
    # shellcheck disable=SC2046
    if timeout $((timeout_s + 30)) "$src/deploy/netns-rehearsal.sh" --build "$build" \
        --set 'network.hidden_sizes=[256,256,256]' --timeout "$timeout_s" $(flags_for "$row") > "$log" 2>&1; then
      echo "  $row #$rep: $(sed -n 's/^summary: .*run \([0-9.]*\) s, \([0-9]*\) transitions\/s;/\2 transitions\/s in \1 s/p' "$log")"
    else
      echo "  $row #$rep: did not finish in $timeout_s s (or failed): $(tail -1 "$log")"
    fi
  done
done

# Per row: medians and ranges over the repetitions that finished.
printf '\n| row | finished | transitions/s (whole run) | steady | weights p50 / p99 (ms) | longest without new weights (s) | lost |\n'
printf '|---|---|---|---|---|---|---|\n'
for row in $rows; do
  cat "$out/$row"-*.log | awk -v row="$row" -v reps="$reps" '
    function med(a, n,   i, j, t) { for (i = 2; i <= n; i++) for (j = i; j > 1 && a[j-1] > a[j]; j--) { t = a[j]; a[j] = a[j-1]; a[j-1] = t }
                                    return n % 2 ? a[(n+1)/2] : (a[n/2] + a[n/2+1]) / 2 }
    function rng(a, n,   i, lo, hi) { lo = a[1]; hi = a[1]; for (i = 2; i <= n; i++) { if (a[i] < lo) lo = a[i]; if (a[i] > hi) hi = a[i] }
                                      return sprintf("%.0f–%.0f", lo, hi) }
    /^summary:/ { n++; for (i = 1; i <= NF; i++) if ($(i) == "transitions/s;") whole[n] = $(i-1)
                  for (i = 1; i <= NF; i++) if ($(i) ~ /^steps_sent=/) { split($(i), s, "="); sent = s[2] }
                  for (i = 1; i <= NF; i++) if ($(i) ~ /^env_steps=/) { split($(i), s, "="); ins = s[2] }
                  lost[n] = sent - ins }
    /steady [0-9]+ transitions/ { for (i = 1; i <= NF; i++) if ($(i) == "steady") steady[n] = $(i+1) }
    /weights latency p50\/p99/ { x = $7 + 0; y = $12 + 0; p50[n] = (x > y ? x : y); x = $9 + 0; y = $14 + 0; p99[n] = (x > y ? x : y) }
    /longest time without new weights/ { g = $9 + 0; h = $12 + 0; gap[n] = (g > h ? g : h) / 1000 }
    END {
      if (n == 0) { printf "| %s | 0 of %d | — | — | — | — | — |\n", row, reps; print "{\"row\": \"" row "\", \"finished\": 0}" > "/dev/stderr"; exit }
      for (i = 1; i <= n; i++) { w[i] = whole[i]; st[i] = steady[i]; a[i] = p50[i]; b[i] = p99[i]; c[i] = gap[i] }
      mw = med(w, n); rw = rng(whole, n); ms = med(st, n); rs = rng(steady, n)
      maxl = 0; for (i = 1; i <= n; i++) if (lost[i] > maxl) maxl = lost[i]
      printf "| %s | %d of %d | %.0f (%s) | %.0f (%s) | %.0f / %.0f | %.1f | %d |\n", row, n, reps, mw, rw, ms, rs, med(a, n), med(b, n), med(c, n), maxl
      printf "{\"row\": \"%s\", \"finished\": %d, \"reps\": %d, \"transitions_per_s_median\": %.1f, \"steady_median\": %.1f, \"weights_p50_ms_median\": %.1f, \"weights_p99_ms_median\": %.1f, \"longest_gap_s_median\": %.2f, \"lost_max\": %d}\n", row, n, reps, mw, ms, med(a, n), med(b, n), med(c, n), maxl > "/dev/stderr"
    }' 2>> "$out/rows.jsonl"
done
echo
cat "$out/rows.jsonl"
