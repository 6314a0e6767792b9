#!/usr/bin/python3
"""rqf-bench-run end to end, tiny: the scaled RQF config for a few episodes after a short warm-up (the replay's
warm-up cut to 1,000 env steps, an eval round every 10 episodes), the bound timed with few updates and steps.
The JSON line must hold every field and every number must be finite; the values are not checked, since the
machine may be loaded. Also: --help exits 0, a bad flag exits 2.

Environment (set by CTest): RQF_BENCH_RUN."""

import json
import os
import math
import subprocess
import unittest

BENCH = os.environ["RQF_BENCH_RUN"]

TOP_LEVEL_NUMBERS = [
    "window_s", "window_updates", "window_env_steps", "window_eval_env_steps", "window_episodes", "updates_per_s",
    "env_steps_per_s", "env_steps_per_update", "env_steps_per_update_config", "ratio_error",
    "insert_lead_env_steps_start", "insert_lead_env_steps_end", "bound_s", "fraction_of_bound",
    "learner_data_wait_s", "learner_data_wait_fraction", "actor_credit_wait_s", "actor_credit_wait_fraction",
    "processes_cpu_cores", "machine_busy_cores", "update_threads", "cpu_cores", "launcher_restarts"]
BOUND_NUMBERS = ["update_ms", "update_threads", "update_core_ms", "env_steps_per_core_s", "cores"]
PROCESS_NUMBERS = ["pid", "cpu_s", "cpu_cores", "main_on_cpu_s", "main_runqueue_s", "main_blocked_s"]
STRINGS = ["cpu_model", "cpu_isa", "build_isa", "blas", "config"]


def is_finite_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool) and math.isfinite(value)


class BenchRunTest(unittest.TestCase):
    def test_help_and_usage_errors(self):
        help_run = subprocess.run([BENCH, "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        self.assertEqual(help_run.returncode, 0)
        self.assertIn("fraction_of_bound", help_run.stdout)
        self.assertIn("usage: rqf-bench-run", help_run.stdout)
        for bad in (["--no-such-flag"], ["--episodes", "0"]):
            run = subprocess.run([BENCH, *bad], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
            self.assertEqual(run.returncode, 2, bad)

    def test_a_tiny_run_prints_every_field_finite(self):
        run = subprocess.run(
            [BENCH, "--warmup-episodes", "20", "--episodes", "10", "--bound-updates", "2", "--bound-repeats", "1",
             "--bound-env-steps", "200", "--timeout-s", "90", "--set", "learner.warmup_env_steps=1000", "--set",
             "evaluation.every_episodes=10", "--set", "evaluation.episodes_per_round=2", "--set",
             "evaluation.trajectories_to_keep=1"],
            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=110)
        self.assertEqual(run.returncode, 0, run.stderr[-3000:])
        lines = run.stdout.strip().splitlines()
        self.assertTrue(lines, run.stderr[-3000:])
        result = json.loads(lines[-1])
        self.assertEqual(result["bench"], "run")
        for key in TOP_LEVEL_NUMBERS:
            self.assertIn(key, result)
            self.assertTrue(is_finite_number(result[key]), f"{key} = {result[key]!r}")
        for key in BOUND_NUMBERS:
            self.assertTrue(is_finite_number(result["bound"].get(key)), f"bound.{key} = {result['bound'].get(key)!r}")
        for key in STRINGS:
            self.assertIsInstance(result[key], str, key)
        # The learner, both train actors of the config, its eval actor and the launcher, over the whole window.
        for name in ("learner", "train-0", "train-1", "eval-0", "launcher"):
            self.assertIn(name, result["processes"])
            for key in PROCESS_NUMBERS:
                value = result["processes"][name].get(key)
                self.assertTrue(is_finite_number(value), f"processes.{name}.{key} = {value!r}")


if __name__ == "__main__":
    unittest.main()
