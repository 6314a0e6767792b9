#!/usr/bin/python3
"""rqf-bench-run: a whole run over DDS against its CPU bound, measured in the same invocation.

  rqf-bench-run [--config configs/scaled-rqf.textproto] [--warmup-episodes 200] [--episodes 500]
                [--update-threads T] [--set FIELD=VALUE ...] [--work-dir DIR] [--keep]

What it does, in order:
  1. The bound, each part timed alone with the run's settings (same OpenBLAS kernel, same thread count):
       rqf-bench-learner --no-torch --threads T  -> the update's wall ms at T threads; update_core_ms = ms x T
       rqf-bench-env --envs K --episodes 0        -> env steps per CPU-second of one core with the policy
                                                     (K = actors.envs_per_actor; random search or exact
                                                     argmax as the config says)
  2. The run: rqf-launch (its own defaults: restarts, log level, progress, the learner's control and
     heartbeat periods) with the config, --update-threads T and these overrides before yours:
       total_training_episodes = warmup + episodes + tail (the tail is never run: the launcher is stopped
       with SIGINT once the window is closed, so the learner never freezes training inside the window),
       evaluation.final_test_episodes = 0 (final tests come after the window), schedule events at or
       after that total moved to its last episode, a DDS domain and topic prefix of this process's own.
  3. The window: from the first learner.csv row written after --warmup-episodes training episodes (train.csv)
     to the first row written after --warmup-episodes + --episodes. Counters are read at those two rows:
     updates and env steps (learner.csv), each process's CPU time (/proc/<pid>/stat utime + stime) and its
     main thread's scheduler times (/proc/<pid>/task/<pid>/schedstat: on CPU, runnable but waiting for a
     CPU), the machine's busy CPU time (/proc/stat), eval episodes' env steps (eval.csv rows of the window:
     episodes x mean_length).

The JSON line (the last line on stdout; times in seconds, rates per second of the window's wall clock):
  updates_per_s, env_steps_per_s        training updates and inserted env steps over the window
  env_steps_per_update                  window env steps / window updates (the config says
                                        learner.env_steps_per_update; ratio_error = |ratio / that - 1|)
  bound.update_ms, update_core_ms       rqf-bench-learner at T threads; core-ms = wall ms x T
  bound.env_steps_per_core_s            rqf-bench-env, per CPU-second of one core
  bound.cores                           CPUs this process may run on (sched_getaffinity)
  bound_s = (updates x update_core_ms / 1000 + (env_steps + eval_env_steps) / env_steps_per_core_s) / cores:
            the least wall time the machine's cores need for the window's work, if nothing else ran and
            nothing waited
  fraction_of_bound = bound_s / window_s (1 = the run is as fast as its parts allow; 0.5 = twice as slow)
  processes.<name>: cpu_s (all threads), cpu_cores (cpu_s / window_s), main_on_cpu_s, main_runqueue_s
            (runnable, waiting for a core), main_blocked_s = window_s - on CPU - runqueue (asleep)
  learner_data_wait_s   the learner's main thread asleep (main_blocked_s): it runs the updates and sleeps in
                        the rate limiter's WaitForPendingUpdate when no update is due, i.e. waits for data.
                        With T > 1 it also includes its waits for the pool's other threads in an update.
  actor_credit_wait_s   the train actors' main threads asleep, summed: the acting thread sleeps only when a
                        Tick cannot step -- out of insert credit (or, rarely, a sink that refused a batch)
  insert_lead_env_steps env steps inserted beyond those the updates done have used up (inserted - warm-up
                        - ratio x updates), at the window's start and end: near the rate limiter's
                        tolerance (learner.rate_limiter_tolerance_env_steps) = the learner is behind and the
                        actors wait for credit; near 0 = the learner waits for data
  machine_busy_cores    every process's CPU use on the machine over the window / window_s (others' included)
  cpu_model, cpu_isa, build_isa, cpu_cores, blas   from rqf-bench-learner's JSON (tools/bench/cpu_info)

The machine should be quiet: other load lowers fraction_of_bound (machine_busy_cores above the processes'
sum shows it). Run it at high priority as the other benchmarks are: `nice -n -15 rqf-bench-run`.

Exit codes: 0 done; 2 a usage or config error (also the launcher's exit 2); 1 a runtime failure (a bench or
the run failed, the window did not close within --timeout-s).
"""

import argparse
import json
import math
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "report"))  # textproto.py, shared with rqf-report

import textproto  # noqa: E402

# Filled in by CMake when the script is configured into the build tree; the fallbacks let it run from the
# source tree with a build in ./build.
SOURCE_DIR = "@RQF_SOURCE_DIR@"
LAUNCH_BINARY = "@RQF_LAUNCH_BINARY@"
BENCH_LEARNER = "@RQF_BENCH_LEARNER_BINARY@"
BENCH_ENV = "@RQF_BENCH_ENV_BINARY@"
if SOURCE_DIR.startswith("@"):
    SOURCE_DIR = os.path.normpath(os.path.join(HERE, "..", ".."))
_BUILD = os.path.join(SOURCE_DIR, "build")
if LAUNCH_BINARY.startswith("@"):
    LAUNCH_BINARY = os.path.join(_BUILD, "tools", "launch", "rqf-launch")
if BENCH_LEARNER.startswith("@"):
    BENCH_LEARNER = os.path.join(_BUILD, "tools", "bench", "rqf-bench-learner")
if BENCH_ENV.startswith("@"):
    BENCH_ENV = os.path.join(_BUILD, "tools", "bench", "rqf-bench-env")

CLOCK_TICKS = os.sysconf("SC_CLK_TCK")  # units of /proc/<pid>/stat's utime and stime
POLL_S = 0.05  # how often the run directory's CSVs are read: the window's edges are this late at most


class UsageError(Exception):
    """Exit 2."""


class RunError(Exception):
    """Exit 1."""


def log(message):
    print(f"rqf-bench-run: {message}", file=sys.stderr, flush=True)


# ---------------------------------------------------------------------------------------------------------
# The config: the fields the bound depends on, from the config file and the --set overrides.


def _override_value(text):
    """An override's value as textproto.parse reads it ('[64,64]', '64,64', 'iqf', '{...}', '"x"', '5')."""
    text = text.strip()
    if text.startswith("{"):
        return textproto.parse("v " + text).first("v")
    if "," in text and not text.startswith("["):
        text = "[" + text + "]"
    values = textproto.parse("v: " + text).get("v", [])
    return values


def apply_override(config, assignment):
    """Applies `path=value` (no indices) to a textproto.Message, as far as the bound's fields need."""
    path, _, value = assignment.partition("=")
    if "[" in path:
        return  # indexed fields (schedule events, one hidden size) do not change the bound's shape here
    parts = path.strip().split(".")
    node = config
    for part in parts[:-1]:
        child = node.first(part)
        if not isinstance(child, textproto.Message):
            child = textproto.Message()
            node[part] = [child]
        node = child
    parsed = _override_value(value)
    if isinstance(parsed, textproto.Message):
        node[parts[-1]] = [parsed]
    else:
        node[parts[-1]] = [v.upper() if isinstance(v, str) and re.fullmatch(r"[A-Za-z_]+", v) else v
                           for v in parsed]


def bound_shape(config):
    """The config's fields that the bound's two benchmarks take, with the config schema's defaults."""
    learner = config.first("learner", textproto.Message())
    network = config.first("network", textproto.Message())
    maximizer = config.first("action_maximizer", textproto.Message())
    actors = config.first("actors", textproto.Message())
    exact = maximizer.first("exact_quadratic") is not None
    search = maximizer.first("random_search", textproto.Message())
    return {
        "algorithm": str(learner.first("algorithm", "RQF")).upper(),
        "target": str(learner.first("target", "MAX")).upper(),
        "matmul_precision": str(learner.first("matmul_precision", "FP32")).upper(),
        "batch_size": int(learner.first("batch_size", 512)),
        "hidden_sizes": [int(h) for h in network.get("hidden_sizes", [256, 256, 256])],
        "maximizer": "exact" if exact else "random_search",
        "num_samples": int(search.first("num_samples", 1000)),
        "envs_per_actor": int(actors.first("envs_per_actor", 1)),
    }


# ---------------------------------------------------------------------------------------------------------
# The bound.


def last_json_line(argv, env, what):
    """Runs `argv` and returns its last stdout line that is a JSON object."""
    log(f"{what}: {' '.join(argv)}")
    result = subprocess.run(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    lines = [line for line in result.stdout.splitlines() if line.startswith("{")]
    if result.returncode != 0 or not lines:
        raise RunError(f"{what} failed (exit {result.returncode}):\n{result.stdout[-2000:]}{result.stderr[-2000:]}")
    return json.loads(lines[-1])


# (algorithm, target) -> rqf-bench-learner's field. SUM is RQF with the identity graph: the same work.
UPDATE_FIELDS = {
    ("RQF", "MAX"): "rqf_ms_per_update",
    ("SUM", "MAX"): "rqf_ms_per_update",
    ("IQF", "MAX"): "iqf_ms_per_update",
    ("RQF", "DOUBLE"): "rqf_double_ms_per_update",
    ("SUM", "DOUBLE"): "rqf_double_ms_per_update",
    ("RQF", "TWIN_MIN"): "rqf_twin_min_ms_per_update",
    ("SUM", "TWIN_MIN"): "rqf_twin_min_ms_per_update",
}


def measure_bound(args, shape, threads, env):
    hidden = shape["hidden_sizes"]
    if len(hidden) != 3 or len(set(hidden)) != 1:
        raise UsageError(f"rqf-bench-learner times 3 equal hidden layers; this config has {hidden}")
    field = UPDATE_FIELDS.get((shape["algorithm"], shape["target"]))
    if shape["matmul_precision"] == "BF16":
        # rqf-bench-learner times the BF16 products for RQF with the max target (SUM: the same work).
        field = "rqf_bf16_ms_per_update" if field == "rqf_ms_per_update" else None
    if field is None:
        raise UsageError(f"rqf-bench-learner does not time {shape['algorithm']} with target {shape['target']} "
                         f"and matmul_precision {shape['matmul_precision']}")
    learner = last_json_line(
        [args.bench_learner_bin, "--no-torch", "--blas-kernel", "inherit", "--threads", str(threads),
         "--batch", str(shape["batch_size"]), "--hidden", str(hidden[0]), "--samples", str(shape["num_samples"]),
         "--warmup", "2", "--updates", str(args.bound_updates), "--repeats", str(args.bound_repeats)],
        env, "the update alone")
    envs = last_json_line(
        [args.bench_env_bin, "--envs", str(shape["envs_per_actor"]), "--episodes", "0",
         "--steps", str(args.bound_env_steps), "--repeats", str(args.bound_repeats)],
        env, "the env step alone")
    env_field = "env_steps_per_s_policy_exact" if shape["maximizer"] == "exact" else "env_steps_per_s_policy"
    if learner.get(field) is None:
        raise UsageError(f"rqf-bench-learner gave no {field} on this CPU (BF16 products need AVX512_BF16)")
    update_ms = float(learner[field])
    # rqf-bench-env's policy is the paper's network with 1000 random-search actions; other shapes are timed
    # with that policy (said in the JSON).
    env_matches = hidden == [256, 256, 256] and (shape["maximizer"] == "exact" or shape["num_samples"] == 1000)
    return {
        "update_ms": update_ms,
        "update_threads": threads,
        "update_core_ms": update_ms * threads,
        "update_field": field,
        "env_steps_per_core_s": float(envs[env_field]),
        "env_field": env_field,
        "env_policy_matches_config": env_matches,
        "cores": len(os.sched_getaffinity(0)),
        "learner_fraction_of_fma_peak": float(learner.get("fraction_of_peak", 0)),
    }, learner


# ---------------------------------------------------------------------------------------------------------
# /proc.


def process_times(pid):
    """(cpu_s of all threads, main thread on-CPU s, main thread runqueue s), or None if it is gone."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            stat = f.read()
        with open(f"/proc/{pid}/task/{pid}/schedstat") as f:
            on_cpu_ns, runqueue_ns = (int(v) for v in f.read().split()[:2])
    except (OSError, ValueError):
        return None
    fields = stat[stat.rindex(")") + 2:].split()  # after "pid (comm) "; fields[0] is the state (field 3)
    utime, stime = int(fields[11]), int(fields[12])  # fields 14 and 15
    return ((utime + stime) / CLOCK_TICKS, on_cpu_ns * 1e-9, runqueue_ns * 1e-9)


def machine_busy_s():
    """Busy CPU-seconds of the whole machine since boot (/proc/stat: all but idle and iowait)."""
    with open("/proc/stat") as f:
        values = [int(v) for v in f.readline().split()[1:]]
    idle = values[3] + (values[4] if len(values) > 4 else 0)
    busy = sum(values[:8]) - idle  # user nice system idle iowait irq softirq steal; guest is within user
    return busy / CLOCK_TICKS


# ---------------------------------------------------------------------------------------------------------
# The run directory's CSVs, read as they grow.


class CsvTail:
    """The complete rows appended to a CSV since the last read (the header kept apart)."""

    def __init__(self, path):
        self.path = path
        self.offset = 0
        self.header = None
        self.rows = 0

    def read(self):
        try:
            with open(self.path, "rb") as f:
                f.seek(self.offset)
                data = f.read()
        except OSError:
            return []
        end = data.rfind(b"\n")
        if end < 0:
            return []
        self.offset += end + 1
        out = []
        for line in data[:end].decode("utf-8", "replace").split("\n"):
            cells = line.split(",")
            if self.header is None:
                self.header = cells
                continue
            self.rows += 1
            out.append(dict(zip(self.header, cells)))
        return out


class Launch:
    """rqf-launch as a child; its output kept (and written to <work dir>/launch.log), child pids parsed."""

    STARTED = re.compile(r"rqf-launch: started (\S+) \(pid (\d+)\)")

    def __init__(self, argv, env, log_path):
        self.pids = {}
        self.restarts = []
        self.final = None
        self.lock = threading.Lock()
        self.log = open(log_path, "w")
        self.process = subprocess.Popen(argv, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                        bufsize=1)
        self.threads = [threading.Thread(target=self._pump, args=(s,), daemon=True)
                        for s in (self.process.stdout, self.process.stderr)]
        for t in self.threads:
            t.start()

    def _pump(self, stream):
        for line in stream:
            with self.lock:
                self.log.write(line)
                m = self.STARTED.search(line)
                if m:
                    if m.group(1) in self.pids:
                        self.restarts.append(m.group(1))
                    self.pids[m.group(1)] = int(m.group(2))
                if line.startswith('{"event":"final"'):
                    self.final = json.loads(line)

    def children(self):
        with self.lock:
            return dict(self.pids)

    def stop(self, timeout_s):
        """SIGINT (rqf-launch stops the learner, then the actors), then SIGKILL to what is left."""
        if self.process.poll() is None:
            self.process.send_signal(signal.SIGINT)
        try:
            self.process.wait(timeout_s)
        except subprocess.TimeoutExpired:
            for pid in self.children().values():  # the processes it started, by id
                try:
                    os.kill(pid, signal.SIGKILL)
                except OSError:
                    pass
            self.process.kill()
            self.process.wait()
        for t in self.threads:
            t.join(5)
        with self.lock:
            self.log.close()
        return self.process.returncode


def snapshot(launch, t):
    now = {"t": t, "machine_busy_s": machine_busy_s(), "processes": {}}
    children = launch.children()
    children["launcher"] = launch.process.pid
    for name, pid in children.items():
        times = process_times(pid)
        if times:
            now["processes"][name] = {"pid": pid, "cpu_s": times[0], "on_cpu_s": times[1], "runqueue_s": times[2]}
    return now


# ---------------------------------------------------------------------------------------------------------
# The bench.


def launcher_default_update_threads(launch_bin):
    """rqf-launch's own default for --update-threads, from its --help ("[1]" after the option)."""
    text = subprocess.run([launch_bin, "--help"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True).stdout
    for line in text.splitlines():
        if "--update-threads" in line:
            # CLI11 writes the default as "--update-threads INT:INT in [1 - 64]=1" (or "... [1]" in older
            # versions): "=word", else the bracket holding one word.
            defaults = re.findall(r"=(\w+)", line) or re.findall(r"\[(\w+)\]", line)
            if defaults and defaults[-1].isdigit():
                return int(defaults[-1])
    raise UsageError("could not read rqf-launch's default --update-threads from its --help (not a number?); "
                     "give --update-threads")


def blas_environment(choice):
    """The environment of every child: OpenBLAS's kernel as --blas-kernel says (see blas_kernel.h)."""
    env = dict(os.environ)
    if choice == "auto":
        env.pop("OPENBLAS_CORETYPE", None)
    elif choice != "inherit":
        env["OPENBLAS_CORETYPE"] = choice
    return env


def run_overrides(args, config, total, work_dir):
    pid = os.getpid()
    overrides = [
        f"total_training_episodes={total}",
        "evaluation.final_test_episodes=0",
        f"transport.domain_id={150 + pid % 80}",
        f'transport.topic_prefix="rqfbenchrun{pid}"',
        f'run.root_dir="{work_dir}"',
        'run.name="run"',
    ]
    schedule = config.first("schedule", textproto.Message())
    for i, event in enumerate(schedule.get("event", [])):
        if int(event.first("at_episode", 0)) >= total:
            overrides.append(f"schedule.event[{i}].at_episode={total - 1}")
    return overrides


def window_result(start, end, shape_config, eval_steps, window_episodes, bound):
    """The JSON's numbers from the window's two snapshots (see the module's docstring)."""
    dt = end["t"] - start["t"]
    updates = end["updates"] - start["updates"]
    env_steps = end["env_steps"] - start["env_steps"]
    ratio_config = float(shape_config.path("learner.env_steps_per_update", 10))
    warmup = float(shape_config.path("learner.warmup_env_steps", 0))
    ratio = env_steps / updates if updates > 0 else float("nan")
    bound_s = (updates * bound["update_core_ms"] / 1000.0
               + (env_steps + eval_steps) / bound["env_steps_per_core_s"]) / bound["cores"]
    processes = {}
    for name, s0 in start["processes"].items():
        s1 = end["processes"].get(name)
        if not s1 or s1["pid"] != s0["pid"]:
            continue  # ended or restarted within the window: its counters do not span it
        cpu = s1["cpu_s"] - s0["cpu_s"]
        on_cpu = s1["on_cpu_s"] - s0["on_cpu_s"]
        runqueue = s1["runqueue_s"] - s0["runqueue_s"]
        processes[name] = {
            "pid": s0["pid"],
            "cpu_s": round(cpu, 3),
            "cpu_cores": round(cpu / dt, 4),
            "main_on_cpu_s": round(on_cpu, 3),
            "main_runqueue_s": round(runqueue, 3),
            "main_blocked_s": round(max(0.0, dt - on_cpu - runqueue), 3),
        }
    if "learner" not in processes:
        raise RunError("the learner ended or restarted within the window")
    train = [p for n, p in processes.items() if n.startswith("train-")]
    credit_wait = sum(p["main_blocked_s"] for p in train)

    def lead(s):
        return s["env_steps"] - warmup - ratio_config * s["updates"]

    ours = sum(p["cpu_s"] for p in processes.values())
    busy = end["machine_busy_s"] - start["machine_busy_s"]
    return {
        "window_s": round(dt, 3),
        "window_updates": updates,
        "window_env_steps": env_steps,
        "window_eval_env_steps": eval_steps,
        "window_episodes": window_episodes,
        "updates_per_s": round(updates / dt, 3),
        "env_steps_per_s": round(env_steps / dt, 2),
        "env_steps_per_update": round(ratio, 4),
        "env_steps_per_update_config": ratio_config,
        "ratio_error": round(abs(ratio / ratio_config - 1), 5),
        "insert_lead_env_steps_start": lead(start),
        "insert_lead_env_steps_end": lead(end),
        "bound_s": round(bound_s, 3),
        "fraction_of_bound": round(bound_s / dt, 4),
        "learner_data_wait_s": processes["learner"]["main_blocked_s"],
        "learner_data_wait_fraction": round(processes["learner"]["main_blocked_s"] / dt, 4),
        "actor_credit_wait_s": round(credit_wait, 3),
        "actor_credit_wait_fraction": round(credit_wait / dt / max(1, len(train)), 4),
        "processes_cpu_cores": round(ours / dt, 4),
        "machine_busy_cores": round(busy / dt, 4),
        "processes": processes,
    }


def bench(args):
    config_path = os.path.abspath(args.config)
    try:
        config = textproto.parse_file(config_path)
    except (OSError, textproto.TextprotoError) as e:
        raise UsageError(f"{config_path}: {e}")
    for assignment in args.set:
        if "=" not in assignment:
            raise UsageError(f"--set {assignment}: expected FIELD=VALUE")
        try:
            apply_override(config, assignment)
        except textproto.TextprotoError as e:
            raise UsageError(f"--set {assignment}: {e}")
    shape = bound_shape(config)
    threads = args.update_threads or launcher_default_update_threads(args.launch_bin)
    env = blas_environment(args.blas_kernel)

    work_dir = args.work_dir or tempfile.mkdtemp(prefix="rqf-bench-run-")
    os.makedirs(work_dir, exist_ok=True)
    run_dir = os.path.join(work_dir, "run")
    if os.path.exists(run_dir):
        raise UsageError(f"{run_dir} exists; give another --work-dir")
    try:
        bound, learner_json = measure_bound(args, shape, threads, env)
        log(f"bound: update {bound['update_ms']:.2f} ms at {threads} thread(s) = {bound['update_core_ms']:.2f} core-ms; "
            f"env {bound['env_steps_per_core_s']:.0f} steps per core-second; {bound['cores']} cores")

        tail = max(50, args.episodes // 4)
        total = args.warmup_episodes + args.episodes + tail
        overrides = run_overrides(args, config, total, work_dir) + list(args.set)
        argv = [args.launch_bin, "--config", config_path, "--run-dir", run_dir, "--no-progress",
                "--update-threads", str(threads)]
        for o in overrides:
            argv += ["--set", o]
        log("the run: " + " ".join(argv))
        launch = Launch(argv, env, os.path.join(work_dir, "launch.log"))
        try:
            window = watch(args, launch, run_dir, work_dir)
        finally:
            code = launch.stop(timeout_s=60)
        if code == 2:
            raise UsageError(f"rqf-launch exited 2 (see {work_dir}/launch.log)")
        if code != 0:
            log(f"rqf-launch exited {code} after the window (see {work_dir}/launch.log)")
        result = window_result(*window, bound)
        result["bound"] = bound

        resolved = bound_shape(textproto.parse_file(os.path.join(run_dir, "config.textproto")))
        if resolved != shape:
            raise RunError(f"the bound was measured for {shape} but the run resolved {resolved}")
        result.update({
            "launcher_restarts": len(launch.restarts),
            "config": os.path.relpath(config_path, SOURCE_DIR) if config_path.startswith(SOURCE_DIR) else config_path,
            "overrides": list(args.set),
            "warmup_episodes": args.warmup_episodes,
            "episodes": args.episodes,
            "update_threads": threads,
            "blas": learner_json.get("blas", ""),
            "cpu_model": learner_json.get("cpu_model", "unknown"),
            "cpu_isa": learner_json.get("cpu_isa", "unknown"),
            "build_isa": learner_json.get("build_isa", "unknown"),
            "cpu_cores": learner_json.get("cpu_cores", 0),
        })
        return result
    finally:
        if not args.keep and not args.work_dir:
            shutil.rmtree(work_dir, ignore_errors=True)
        elif args.keep:
            log(f"kept {work_dir}")


def watch(args, launch, run_dir, work_dir):
    learner_csv = CsvTail(os.path.join(run_dir, "learner.csv"))
    train_csv = CsvTail(os.path.join(run_dir, "train.csv"))
    eval_csv = CsvTail(os.path.join(run_dir, "eval.csv"))
    config = None
    start = end = None
    start_episodes = 0
    eval_steps = 0
    started = time.monotonic()
    while end is None:
        if time.monotonic() - started > args.timeout_s:
            raise RunError(f"the window did not close within --timeout-s {args.timeout_s}")
        if launch.process.poll() is not None:
            code = launch.process.returncode
            if code == 2:
                raise UsageError(f"rqf-launch exited 2: a usage or config error ({work_dir}/launch.log; --keep keeps it)")
            raise RunError(f"rqf-launch exited {code} before the window closed ({work_dir}/launch.log; --keep keeps it)")
        time.sleep(POLL_S)
        t = time.monotonic()
        train_csv.read()
        eval_rows = eval_csv.read()
        if start is not None:
            for row in eval_rows:
                if row.get("final_test") != "1":
                    eval_steps += int(float(row["episodes"]) * float(row["mean_length"]) + 0.5)
        rows = learner_csv.read()
        if not rows:
            continue
        if config is None:
            config = textproto.parse_file(os.path.join(run_dir, "config.textproto"))
        row = rows[-1]
        episodes = train_csv.rows
        if start is None and episodes >= args.warmup_episodes:
            start = snapshot(launch, t)
            start.update(updates=int(row["updates"]), env_steps=int(row["env_steps"]))
            start_episodes = episodes
            log(f"window opens at {episodes} episodes, {start['updates']} updates")
        elif start is not None and episodes >= args.warmup_episodes + args.episodes:
            end = snapshot(launch, t)
            end.update(updates=int(row["updates"]), env_steps=int(row["env_steps"]))
            log(f"window closes at {episodes} episodes, {end['updates']} updates")
    if end["updates"] <= start["updates"]:
        raise RunError("no update within the window: raise --episodes")
    return start, end, config, eval_steps, train_csv.rows - start_episodes


def finite_json(value):
    """NaN and infinities as null: the line stays JSON (a NaN means a rate without a denominator)."""
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: finite_json(v) for k, v in value.items()}
    if isinstance(value, list):
        return [finite_json(v) for v in value]
    return value


def main(argv=None):
    parser = argparse.ArgumentParser(
        prog="rqf-bench-run", formatter_class=argparse.RawDescriptionHelpFormatter, description=__doc__,
        epilog="Example: nice -n -15 build/tools/bench/rqf-bench-run --episodes 500 --update-threads 2")
    parser.add_argument("--config", default=os.path.join(SOURCE_DIR, "configs", "scaled-rqf.textproto"),
                        help="the run's config (default: %(default)s)")
    parser.add_argument("--warmup-episodes", type=int, default=200,
                        help="training episodes before the window (process start, DDS discovery, the replay's "
                             "warm-up; default %(default)s)")
    parser.add_argument("--episodes", type=int, default=500, help="training episodes measured (default %(default)s)")
    parser.add_argument("--update-threads", type=int, default=0,
                        help="the learner's update threads, for the run and the update's bound (default: "
                             "rqf-launch's own default, read from its --help)")
    parser.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                        help="a config override after the bench's own (repeatable; rqf-launch --set syntax)")
    parser.add_argument("--blas-kernel", default="auto",
                        help="OpenBLAS kernel of the benchmarks and the run: auto (unset OPENBLAS_CORETYPE, "
                             "OpenBLAS detects the CPU), inherit (the environment's), or a core name "
                             "(default %(default)s)")
    parser.add_argument("--bound-updates", type=int, default=10,
                        help="updates per timed repeat of the update's bound (default %(default)s)")
    parser.add_argument("--bound-env-steps", type=int, default=2000,
                        help="env steps per timed repeat of the env's bound (default %(default)s)")
    parser.add_argument("--bound-repeats", type=int, default=3,
                        help="timed repeats of each bound; the median counts (default %(default)s)")
    parser.add_argument("--timeout-s", type=float, default=3600, help="give up if the window has not closed")
    parser.add_argument("--work-dir", default="", help="where the run goes (default: a temporary folder, removed)")
    parser.add_argument("--keep", action="store_true", help="keep the work folder (its path goes to stderr)")
    parser.add_argument("--launch-bin", default=LAUNCH_BINARY, help="rqf-launch (default %(default)s)")
    parser.add_argument("--bench-learner-bin", default=BENCH_LEARNER, help="rqf-bench-learner (default %(default)s)")
    parser.add_argument("--bench-env-bin", default=BENCH_ENV, help="rqf-bench-env (default %(default)s)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    for name in ("warmup_episodes", "episodes", "bound_updates", "bound_env_steps", "bound_repeats"):
        if getattr(args, name) < 1:
            print(f"rqf-bench-run: --{name.replace('_', '-')} must be >= 1", file=sys.stderr)
            return 2
    if args.update_threads < 0 or args.timeout_s <= 0:
        print("rqf-bench-run: --update-threads must be >= 1 and --timeout-s > 0", file=sys.stderr)
        return 2
    for binary in (args.launch_bin, args.bench_learner_bin, args.bench_env_bin):
        if not os.access(binary, os.X_OK):
            print(f"rqf-bench-run: {binary} is not an executable (build it first)", file=sys.stderr)
            return 2
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(1))  # through the finally blocks: the run is stopped
    try:
        result = bench(args)
    except UsageError as e:
        print(f"rqf-bench-run: {e}", file=sys.stderr)
        return 2
    except (RunError, OSError, KeyError, ValueError) as e:
        print(f"rqf-bench-run: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("rqf-bench-run: interrupted", file=sys.stderr)
        return 1
    print(f"rqf-bench-run: {result['updates_per_s']:.1f} updates/s, {result['env_steps_per_s']:.0f} env steps/s, "
          f"fraction of the bound {result['fraction_of_bound']:.3f} ({result['bound_s']:.1f} s of {result['window_s']:.1f} s)",
          file=sys.stderr)
    print(f"CPU: {result['cpu_model']} ({result['cpu_cores']} cores, {result['cpu_isa']}; this build: "
          f"{result['build_isa']})", file=sys.stderr)
    line = {"bench": "run"}
    line.update(result)
    print(json.dumps(finite_json(line), separators=(",", ":")), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
