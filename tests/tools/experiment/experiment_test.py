#!/usr/bin/python3
"""rqf-experiment with real runs (rqf-launch: learner + actor processes over DDS, the smoke config): a run
interrupted with SIGINT is resumed from its checkpoint by the next invocation, not restarted, and a complete
run is skipped; bad specs and a directory holding another cell's run exit 2; the scaled schedule's dry run
lists IQF and RQF x 3 seeds on distinct DDS domains.

Environment (set by CTest): RQF_EXPERIMENT, RQF_LAUNCH_BINARY, RQF_SOURCE_DIR."""

import json
import os
import shutil
import signal
import subprocess
import tempfile
import time
import unittest

EXPERIMENT = os.environ["RQF_EXPERIMENT"]
LAUNCH = os.environ["RQF_LAUNCH_BINARY"]
SMOKE = os.path.join(os.environ["RQF_SOURCE_DIR"], "configs", "smoke.textproto")
EPISODES = 300  # the smoke config stretched to ~10 s, long enough to interrupt after a checkpoint


def events(stdout):
    return [json.loads(line) for line in stdout.splitlines() if line.startswith("{")]


def train_rows(run_dir):
    with open(os.path.join(run_dir, "train.csv")) as f:
        return f.readlines()


class ExperimentTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="rqf-experiment-test-")
        self.root = os.path.join(self.tmp, "exp")
        self.run_dir = os.path.join(self.root, "rqf-seed3")

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def argv(self, *extra):
        return [EXPERIMENT, "--config", f"RQF={SMOKE}", "--seeds", "3", "--root", self.root, "--set",
                f"total_training_episodes={EPISODES}", "--launch-bin", LAUNCH, "--dds-domain-base", "81",
                "--progress-period-s", "1", *extra]

    def run_experiment(self, *extra, timeout=240):
        return subprocess.run(self.argv(*extra), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                              timeout=timeout)

    def test_an_interrupted_run_is_resumed_not_restarted_and_a_complete_one_skipped(self):
        runner = subprocess.Popen(self.argv(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
        try:
            # Interrupt once a checkpoint exists and some episodes were trained (bounded: 120 s).
            deadline = time.monotonic() + 120
            checkpoints = os.path.join(self.run_dir, "checkpoints")
            while time.monotonic() < deadline:
                if (os.path.isdir(checkpoints) and any(n.endswith(".binpb") for n in os.listdir(checkpoints))
                        and os.path.isfile(os.path.join(self.run_dir, "train.csv"))
                        and len(train_rows(self.run_dir)) > 60):
                    break
                self.assertIsNone(runner.poll(), "the run ended before it could be interrupted")
                time.sleep(0.1)
            else:
                self.fail("no checkpoint within 120 s")
            runner.send_signal(signal.SIGINT)
            stdout, stderr = runner.communicate(timeout=120)
        finally:
            if runner.poll() is None:
                runner.kill()
                runner.wait()
        self.assertEqual(runner.returncode, 0, stderr)
        final = events(stdout)[-1]
        self.assertEqual(final["event"], "final")
        self.assertEqual(final["runs"], {"rqf-seed3": "stopped"})
        self.assertTrue(final["stopped_by_signal"])
        with open(os.path.join(self.run_dir, "run_id")) as f:
            run_id = f.read().strip()
        rows_before = train_rows(self.run_dir)
        self.assertLess(len(rows_before) - 1, EPISODES, "the interruption came too late to test a resume")

        second = self.run_experiment()
        self.assertEqual(second.returncode, 0, second.stderr)
        started = [e for e in events(second.stdout) if e["event"] == "run_start"]
        self.assertEqual([e["action"] for e in started], ["resume"])
        self.assertEqual(events(second.stdout)[-1]["runs"], {"rqf-seed3": "complete"})
        with open(os.path.join(self.run_dir, "run_id")) as f:
            self.assertEqual(f.read().strip(), run_id, "a resumed run keeps its run id")
        rows_after = train_rows(self.run_dir)
        self.assertEqual(rows_after[:len(rows_before)], rows_before, "the episodes trained before are kept")
        self.assertGreaterEqual(int(rows_after[-1].split(",")[0]), EPISODES)
        with open(os.path.join(self.run_dir, "learner.log")) as f:
            log = f.read()
        self.assertIn(f"resuming run '{run_id}'", log)
        self.assertIn("the run is complete", log)

        mtime = os.path.getmtime(os.path.join(self.run_dir, "train.csv"))
        third = self.run_experiment(timeout=30)
        self.assertEqual(third.returncode, 0, third.stderr)
        self.assertEqual([e["event"] for e in events(third.stdout)], ["run_end", "final"])
        self.assertEqual(events(third.stdout)[0]["state"], "skipped")
        self.assertEqual(os.path.getmtime(os.path.join(self.run_dir, "train.csv")), mtime)

    def test_a_directory_holding_another_seed_exits_2(self):
        os.makedirs(self.run_dir)
        with open(os.path.join(self.run_dir, "run_id"), "w") as f:
            f.write("other\n")
        with open(SMOKE) as src, open(os.path.join(self.run_dir, "config.textproto"), "w") as dst:
            dst.write(src.read())  # the smoke config's seed is 7, the cell's is 3
        result = self.run_experiment(timeout=30)
        self.assertEqual(result.returncode, 2)
        self.assertIn("holds a RQF run of seed 7, not RQF seed 3", result.stderr)

    def test_bad_specs_exit_2(self):
        cases = [
            (["--schedule", "huge"], "invalid choice"),
            (["--config", "RQF=/no/such.textproto"], "no such file"),
            (["--set", "run.seed=4"], "the grid sets the seed"),
            (["--parallel", "0"], "at least 1"),
        ]
        for extra, message in cases:
            result = subprocess.run([EXPERIMENT, "--root", self.root, "--config", f"RQF={SMOKE}", *extra],
                                    stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
            self.assertEqual(result.returncode, 2, extra)
            self.assertIn(message, result.stderr, extra)
        spec = os.path.join(self.tmp, "bad.spec")
        with open(spec, "w") as f:
            f.write("seeds = 1 2\nepisodes = 5\n")
        result = subprocess.run([EXPERIMENT, "--spec", spec, "--schedule", "scaled"], stdout=subprocess.PIPE,
                                stderr=subprocess.PIPE, text=True, timeout=30)
        self.assertEqual(result.returncode, 2)
        self.assertIn("bad.spec:2: unknown key 'episodes'", result.stderr)

    def test_a_launcher_config_error_exits_2_and_a_failing_launcher_exits_1(self):
        result = self.run_experiment("--set", "no_such_field=3", timeout=60)
        self.assertEqual(result.returncode, 2, result.stderr)
        self.assertEqual(events(result.stdout)[-1]["runs"], {"rqf-seed3": "failed"})
        with open(os.path.join(self.root, "logs", "rqf-seed3.log")) as f:
            self.assertIn("no_such_field", f.read())
        failing = subprocess.run([EXPERIMENT, "--config", f"RQF={SMOKE}", "--seeds", "3", "--root",
                                  os.path.join(self.tmp, "other"), "--launch-bin", "/bin/false"],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
        self.assertEqual(failing.returncode, 1, failing.stderr)
        self.assertIn("rqf-seed3 failed (rqf-launch exit 1)", failing.stderr)

    def test_the_scaled_schedule_is_iqf_and_rqf_times_three_seeds_on_distinct_domains(self):
        spec = os.path.join(self.tmp, "scaled.spec")
        with open(spec, "w") as f:
            f.write("# the scaled experiment\nschedule = scaled\nseeds = 1 2 3\nroot = runs\nparallel = 2\n")
        result = subprocess.run([EXPERIMENT, "--spec", spec, "--dry-run", "--launch-bin", LAUNCH],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
        self.assertEqual(result.returncode, 0, result.stderr)
        commands = [line.split() for line in result.stdout.splitlines() if line.startswith(LAUNCH)]
        self.assertEqual(len(commands), 6)
        dirs = [c[c.index("--run-dir") + 1] for c in commands]
        self.assertEqual([os.path.basename(d) for d in dirs],
                         [f"{a}-seed{s}" for a in ("iqf", "rqf") for s in (1, 2, 3)])
        self.assertTrue(all(d.startswith(os.path.join(self.tmp, "runs")) for d in dirs))
        self.assertEqual(len({c[c.index("--dds-domain") + 1] for c in commands}), 6)
        for c in commands:
            config = c[c.index("--config") + 1]
            self.assertRegex(config, r"configs/scaled-(iqf|rqf)\.textproto$")
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "runs")), "a dry run starts nothing")

    def test_the_stable_schedule_is_iqf_rqf_sum_and_rqf_c0_with_their_stable_configs(self):
        result = subprocess.run([EXPERIMENT, "--schedule", "stable", "--seeds", "1", "2", "--root",
                                 os.path.join(self.tmp, "stable"), "--dry-run", "--launch-bin", LAUNCH],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
        self.assertEqual(result.returncode, 0, result.stderr)
        commands = [line.split() for line in result.stdout.splitlines() if line.startswith(LAUNCH)]
        dirs = [os.path.basename(c[c.index("--run-dir") + 1]) for c in commands]
        self.assertEqual(dirs, [f"{a}-seed{s}" for a in ("iqf", "rqf", "sum", "rqf_c0") for s in (1, 2)])
        configs = [os.path.basename(c[c.index("--config") + 1]) for c in commands]
        self.assertEqual(configs[::2], ["stable-iqf.textproto", "stable-rqf.textproto", "stable-sum.textproto",
                                        "stable-rqf-c0.textproto"])

    def test_the_strong_schedule_is_iqf_rqf_and_sum_with_their_strong_configs(self):
        result = subprocess.run([EXPERIMENT, "--schedule", "strong", "--seeds", "1", "2", "3", "4", "5", "--root",
                                 os.path.join(self.tmp, "strong"), "--dry-run", "--launch-bin", LAUNCH],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
        self.assertEqual(result.returncode, 0, result.stderr)
        commands = [line.split() for line in result.stdout.splitlines() if line.startswith(LAUNCH)]
        dirs = [os.path.basename(c[c.index("--run-dir") + 1]) for c in commands]
        self.assertEqual(dirs, [f"{a}-seed{s}" for a in ("iqf", "rqf", "sum") for s in range(1, 6)])
        configs = [os.path.basename(c[c.index("--config") + 1]) for c in commands]
        self.assertEqual(configs[::5], ["strong-iqf.textproto", "strong-rqf.textproto", "strong-sum.textproto"])

    def test_the_paper_strong_schedule_is_iqf_and_rqf_at_the_papers_length(self):
        result = subprocess.run([EXPERIMENT, "--schedule", "paper-strong", "--seeds", "1", "--root",
                                 os.path.join(self.tmp, "paper-strong"), "--dry-run", "--launch-bin", LAUNCH],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
        self.assertEqual(result.returncode, 0, result.stderr)
        commands = [line.split() for line in result.stdout.splitlines() if line.startswith(LAUNCH)]
        configs = [os.path.basename(c[c.index("--config") + 1]) for c in commands]
        self.assertEqual(configs, ["paper-strong-iqf.textproto", "paper-strong-rqf.textproto"])
        self.assertIn("(60000 episodes", result.stderr)

    def test_snapshot_replay_reaches_every_launch_and_is_off_by_default(self):
        result = subprocess.run([EXPERIMENT, "--schedule", "strong", "--seeds", "1", "--root",
                                 os.path.join(self.tmp, "strong"), "--dry-run", "--snapshot-replay",
                                 "--launch-bin", LAUNCH],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
        self.assertEqual(result.returncode, 0, result.stderr)
        commands = [line.split() for line in result.stdout.splitlines() if line.startswith(LAUNCH)]
        self.assertEqual(len(commands), 3)
        self.assertTrue(all("--snapshot-replay" in c for c in commands))
        without = subprocess.run([EXPERIMENT, "--schedule", "strong", "--seeds", "1", "--root",
                                  os.path.join(self.tmp, "strong"), "--dry-run", "--launch-bin", LAUNCH],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=30)
        self.assertFalse(any("--snapshot-replay" in line for line in without.stdout.splitlines()))


if __name__ == "__main__":
    unittest.main(verbosity=2)
