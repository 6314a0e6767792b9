#!/usr/bin/python3
"""rqf-experiment: runs the paper's experiment -- the grid algorithm x seed -- through rqf-launch.

  rqf-experiment --schedule scaled --seeds 1 2 3 --root runs/scaled [--parallel K]
  rqf-experiment --spec FILE [flags that override it]
  rqf-experiment --config RQF=configs/smoke.textproto --config IQF=my-iqf.textproto --seeds 1 2 ...

Each run is <root>/<algo>-seed<k>, started with --set run.seed=k (plus every --set), on its own DDS domain
(--dds-domain-base + its index in the grid) and topic prefix, so that --parallel runs never meet. Run again
after an interruption: a complete run is skipped, an unfinished one resumed from its newest checkpoint
(rqf-launch --resume; with --snapshot-replay the checkpoints hold the replay too, so that the resumed run keeps
it), a missing one started. Ctrl-C / SIGTERM stop the running launchers cleanly (their
runs stay resumable). rqf-launch's output goes to <root>/logs/<algo>-seed<k>.log. For speed the learner gets
--update-threads 2 and the runs start without OPENBLAS_CORETYPE (--blas-kernel auto); see --help.

Progress on stderr every --progress-period-s: per run episodes done / total and ETA, and the experiment's
ETA. JSON lines on stdout: {"event":"run_start"|"run_end"|"final",...}.

Exit codes: 0 every run complete, or stopped by a signal (resumable); 2 a usage, spec or config error (also
a run directory that holds another cell's run, or a launcher that exited 2); 1 a run failed.
"""

import argparse
import ctypes
import json
import os
import signal
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
sys.path.insert(0, os.path.join(HERE, "..", "report"))  # textproto.py, shared with rqf-report

from experiment_spec import SCHEDULES, SpecError, build_grid, read_spec_file  # noqa: E402
from run_state import RESUME, SKIP, START, RunStateError, decide, episodes_done, expected_run  # noqa: E402

# Filled in by CMake when the script is installed into the build tree; the source-tree fallbacks let the
# script run from tools/experiment/ too.
SOURCE_DIR = "@RQF_SOURCE_DIR@"
LAUNCH_BINARY = "@RQF_LAUNCH_BINARY@"
if SOURCE_DIR.startswith("@"):
    SOURCE_DIR = os.path.normpath(os.path.join(HERE, "..", ".."))
if LAUNCH_BINARY.startswith("@"):
    LAUNCH_BINARY = os.path.join(SOURCE_DIR, "build", "tools", "launch", "rqf-launch")

RATE_WINDOW_S = 300  # the ETA's rate: episodes over the last 5 minutes

_stop_signal = 0  # the last SIGINT / SIGTERM received
_stop_count = 0   # how many


def _on_signal(signum, _frame):
    global _stop_signal, _stop_count
    _stop_signal = signum
    _stop_count += 1


def _die_with_parent():
    """In the child before exec: SIGTERM if the runner dies (no orphan launchers after a SIGKILL)."""
    try:
        ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
    except OSError:
        pass


def emit(event, **fields):
    print(json.dumps({"event": event, **fields}), flush=True)


def fmt_duration(seconds):
    if seconds is None:
        return "?"
    seconds = int(seconds)
    h, rest = divmod(seconds, 3600)
    m, s = divmod(rest, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"


class RunSlot:
    """One cell of the grid while the runner handles it."""

    def __init__(self, plan, total):
        self.plan = plan
        self.total = total          # training episodes of the run
        self.action = None          # START / RESUME / SKIP
        self.process = None
        self.started = None
        self.episodes_at_start = 0
        self.state = "pending"      # pending, running, complete, skipped, stopped, failed
        self.exit_code = None
        self.final = None           # rqf-launch's final JSON line
        self.log_path = None
        self.samples = []           # (monotonic time, episodes done), the rate's window

    def done_episodes(self):
        if self.state in ("complete", "skipped"):
            return self.total
        return min(self.total, episodes_done(self.plan.run_dir))

    def rate(self, now):
        """Episodes per second over the last RATE_WINDOW_S (since the start while younger), None before the
        first episode. A window, not the whole run: the warm-up's fast episodes would make the ETA short."""
        if self.started is None:
            return None
        done = self.done_episodes()
        self.samples.append((now, done))
        while len(self.samples) > 2 and now - self.samples[1][0] >= RATE_WINDOW_S:
            self.samples.pop(0)
        t0, d0 = self.samples[0]
        return (done - d0) / (now - t0) if done > d0 and now > t0 else None


def launch_argv(args, slot):
    plan = slot.plan
    domain = args.dds_domain_base + plan.index
    argv = [args.launch_bin]
    if slot.action == START:
        argv += ["--config", plan.config_path]
        for s in plan.sets:
            argv += ["--set", s]
    else:
        argv += ["--resume"]
    argv += ["--run-dir", plan.run_dir, "--dds-domain", str(domain), "--dds-prefix", f"rqfexp{plan.index}/",
             "--update-threads", str(args.update_threads), "--no-progress"]
    if args.snapshot_replay:
        argv += ["--snapshot-replay"]
    argv += args.launch_arg
    return argv


def start(args, slot, log_dir):
    slot.episodes_at_start = episodes_done(slot.plan.run_dir) if slot.action == RESUME else 0
    argv = launch_argv(args, slot)
    log_path = os.path.join(log_dir, f"{slot.plan.name}.log")
    log = open(log_path, "a", encoding="utf-8")
    log.write(f"\n# rqf-experiment {time.strftime('%Y-%m-%dT%H:%M:%S')} (blas kernel: {args.blas_kernel}): "
              f"{' '.join(argv)}\n")
    log.flush()
    slot.log_path = log_path
    slot.started = time.monotonic()
    slot.samples = [(slot.started, slot.episodes_at_start)]
    try:
        env = dict(os.environ)
        if args.blas_kernel == "auto":
            env.pop("OPENBLAS_CORETYPE", None)
            env.pop("OPENBLAS_L2_SIZE", None)
        slot.process = subprocess.Popen(argv, stdout=log, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL,
                                        env=env, start_new_session=True, preexec_fn=_die_with_parent)
    except OSError as e:
        slot.state = "failed"
        print(f"rqf-experiment: {slot.plan.name}: cannot start {argv[0]}: {e}", file=sys.stderr, flush=True)
        emit("run_end", run=slot.plan.name, state="failed", exit_code=None, run_dir=slot.plan.run_dir)
        return
    finally:
        log.close()
    slot.state = "running"
    emit("run_start", run=slot.plan.name, action=slot.action, run_dir=slot.plan.run_dir,
         dds_domain=args.dds_domain_base + slot.plan.index, log=log_path)


def final_line(log_path):
    """rqf-launch's last {"event":"final",...} line in the log, parsed, or None."""
    last = None
    try:
        with open(log_path, encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.startswith('{"event":"final"'):
                    last = line
    except OSError:
        return None
    try:
        return json.loads(last) if last else None
    except json.JSONDecodeError:
        return None


def finish(slot, stop_requested):
    slot.exit_code = slot.process.returncode
    slot.final = final_line(slot.log_path)
    completed = bool(slot.final and slot.final.get("completed"))
    if slot.exit_code == 0 and completed:
        slot.state = "complete"
    elif slot.exit_code == 0 and stop_requested:
        slot.state = "stopped"
    else:
        slot.state = "failed"
    emit("run_end", run=slot.plan.name, state=slot.state, exit_code=slot.exit_code,
         seconds=round(time.monotonic() - slot.started, 1), run_dir=slot.plan.run_dir,
         run_id=(slot.final or {}).get("run_id"))
    if slot.state == "failed":
        print(f"rqf-experiment: {slot.plan.name} failed (rqf-launch exit {slot.exit_code}); see {slot.log_path}",
              file=sys.stderr, flush=True)


def progress_line(slots, now):
    parts = []
    remaining = 0
    rates = []
    for s in slots:
        done = s.done_episodes()
        remaining += s.total - done
        if s.state == "running":
            rate = s.rate(now)
            if rate:
                rates.append(rate)
            eta = (s.total - done) / rate if rate else None
            parts.append(f"{s.plan.name} {done}/{s.total} ({100 * done / max(1, s.total):.0f}%, "
                         f"ETA {fmt_duration(eta)})")
    finished = sum(s.state in ("complete", "skipped") for s in slots)
    total = sum(s.total for s in slots)
    # The experiment's ETA: what is left of every run at the rate of the runs going now (per-run mean rate
    # times the runs that go at once; parallel runs share the cores, which the measured rates include).
    eta = remaining / sum(rates) if rates else None
    return (f"[rqf-experiment] {finished}/{len(slots)} runs done, {total - remaining}/{total} episodes "
            f"({100 * (total - remaining) / max(1, total):.0f}%), ETA {fmt_duration(eta)} | " +
            (" | ".join(parts) if parts else "no run going"))


def parse_args(argv):
    parser = argparse.ArgumentParser(prog="rqf-experiment", description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=__doc__.split("\n\n", 1)[1])
    parser.add_argument("--spec", help="experiment spec file (see tools/experiment/experiment_spec.py)")
    parser.add_argument("--schedule", choices=sorted(SCHEDULES),
                        help="the configs of the algorithms: paper and scaled (IQF, RQF), stable (IQF, RQF, SUM, "
                             "RQF_C0 with the stabilised learner), strong (IQF, RQF, SUM with the learner of the "
                             "learning-strength screening), paper-strong (IQF, RQF: the paper's schedule with that "
                             "learner)")
    parser.add_argument("--config", action="append", default=[], metavar="ALGO=FILE",
                        help="one algorithm's config (repeatable; replaces the schedule's for ALGO)")
    parser.add_argument("--seeds", nargs="+", type=int, help="seeds (default 1 2 3, the paper's three runs)")
    parser.add_argument("--root", help="directory of the runs (default runs/experiment-<schedule>)")
    parser.add_argument("--parallel", type=int, help="runs at once (default 1; they share the cores)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="config override for every run (repeatable), after the spec file's")
    parser.add_argument("--dds-domain-base", type=int, default=40,
                        help="run i of the grid uses DDS domain base + i (default 40)")
    parser.add_argument("--launch-bin", default=LAUNCH_BINARY, help=f"rqf-launch (default {LAUNCH_BINARY})")
    parser.add_argument("--update-threads", type=int, default=2,
                        help="the learner's update threads (default 2: the learner is the bottleneck, one update "
                             "of the paper's shape takes 7.6 ms on both cores, docs/BENCHMARKS.md)")
    parser.add_argument("--blas-kernel", choices=["auto", "env"], default="auto",
                        help="auto (default): the runs start without OPENBLAS_CORETYPE, so OpenBLAS uses the kernel "
                             "it detects (measured 7.6 ms per update against 12.9 ms with this machine's "
                             "OPENBLAS_CORETYPE=Haswell, docs/BENCHMARKS.md); env: the environment as it is")
    parser.add_argument("--snapshot-replay", action="store_true",
                        help="every run's checkpoints also hold its replay (rqf-launch --snapshot-replay), so that "
                             "a run resumed after an interruption continues with the replay it had instead of "
                             "warming up an empty one (checkpoints of ~0.1-0.7 GB each)")
    parser.add_argument("--launch-arg", action="append", default=[], metavar="ARG",
                        help="extra argument for every rqf-launch, e.g. --launch-arg=--log-level=warn")
    parser.add_argument("--progress-period-s", type=float, default=30, help="progress line period (default 30)")
    parser.add_argument("--dry-run", action="store_true", help="print what each run would do and exit")
    return parser.parse_args(argv)


def resolve(args):
    spec = read_spec_file(args.spec) if args.spec else {}
    schedule = args.schedule or spec.get("schedule")
    configs = dict(spec.get("configs", {}))
    for item in args.config:
        algo, sep, path = item.partition("=")
        if not sep or not algo or not path:
            raise SpecError(f"--config {item!r}: expected ALGO=FILE")
        configs[algo.strip()] = os.path.abspath(path)
    seeds = args.seeds or spec.get("seeds") or [1, 2, 3]
    root = os.path.abspath(args.root or spec.get("root") or os.path.join("runs", f"experiment-{schedule or 'custom'}"))
    parallel = args.parallel if args.parallel is not None else spec.get("parallel", 1)
    if parallel < 1:
        raise SpecError(f"--parallel {parallel}: at least 1")
    sets = spec.get("sets", []) + args.set
    plans = build_grid(schedule, configs, seeds, sets, root, SOURCE_DIR)
    if not 0 <= args.dds_domain_base or args.dds_domain_base + len(plans) - 1 > 232:
        raise SpecError(f"--dds-domain-base {args.dds_domain_base}: domains base..base+{len(plans) - 1} "
                        "must lie in 0..232")
    if not 1 <= args.update_threads <= 64:
        raise SpecError(f"--update-threads {args.update_threads}: 1..64")
    if args.progress_period_s <= 0:
        raise SpecError("--progress-period-s must be positive")
    return plans, root, parallel


def main(argv=None):
    try:
        args = parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    try:
        plans, root, parallel = resolve(args)
        slots = []
        for plan in plans:
            _, total = expected_run(plan)
            slot = RunSlot(plan, total)
            slot.action = decide(plan)
            slots.append(slot)
    except (SpecError, RunStateError) as e:
        print(f"rqf-experiment: {e}", file=sys.stderr)
        return 2
    if not os.access(args.launch_bin, os.X_OK):
        print(f"rqf-experiment: {args.launch_bin} is not an executable (build rqf-launch, or --launch-bin)",
              file=sys.stderr)
        return 2

    for slot in slots:
        print(f"rqf-experiment: {slot.plan.name}: {slot.action} {slot.plan.run_dir} "
              f"({slot.total} episodes, {slot.plan.config_path})", file=sys.stderr)
        if args.dry_run:
            print(" ".join(launch_argv(args, slot)) if slot.action != SKIP else f"# {slot.plan.name}: complete")
    if args.dry_run:
        return 0

    for s in slots:
        if s.action == SKIP:
            s.state = "skipped"
            emit("run_end", run=s.plan.name, state="skipped", run_dir=s.plan.run_dir)
    signal.signal(signal.SIGINT, _on_signal)
    signal.signal(signal.SIGTERM, _on_signal)
    log_dir = os.path.join(root, "logs")
    os.makedirs(log_dir, exist_ok=True)
    began = time.monotonic()
    last_progress = began
    signals_seen = 0  # how many of our stop signals were passed on
    while True:
        running = [s for s in slots if s.state == "running"]
        if _stop_count > signals_seen:
            # The first signal: SIGINT to every launcher (a clean, resumable stop); any later one: SIGTERM.
            sig = signal.SIGINT if signals_seen == 0 else signal.SIGTERM
            signals_seen = _stop_count
            print(f"rqf-experiment: signal {_stop_signal}: stopping {len(running)} run(s) (resumable)",
                  file=sys.stderr, flush=True)
            for s in running:
                s.process.send_signal(sig)
        for s in running:
            if s.process.poll() is not None:
                finish(s, bool(_stop_signal))
        if not _stop_signal:
            for s in slots:
                if sum(x.state == "running" for x in slots) >= parallel:
                    break
                if s.state == "pending":
                    start(args, s, log_dir)
        if not any(s.state in ("running", "pending") for s in slots) or (
                _stop_signal and not any(s.state == "running" for s in slots)):
            break
        now = time.monotonic()
        if now - last_progress >= args.progress_period_s:
            last_progress = now
            print(progress_line(slots, now), file=sys.stderr, flush=True)
        time.sleep(0.2)

    states = {s.plan.name: s.state for s in slots}
    emit("final", root=root, runs=states, seconds=round(time.monotonic() - began, 1),
         complete=sum(v in ("complete", "skipped") for v in states.values()), total=len(slots),
         stopped_by_signal=bool(_stop_signal))
    failed = [s for s in slots if s.state == "failed"]
    if failed:
        return 2 if all(s.exit_code == 2 for s in failed) else 1
    if _stop_signal:
        print("rqf-experiment: stopped; run the same command again to resume", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
