#!/usr/bin/python3
"""README's pipeline `rqf-experiment ... --root exp` then `rqf-report --runs exp/*`: the glob also matches what
rqf-experiment puts beside the runs (exp/logs/) and whatever else sits there (a report folder, a file). The
report skips those with a note and reports the runs; a glob that matches no run at all is still an error.

The run directories are fabricated with the files rqf-report reads (run_id, config.textproto, eval.csv), in
the layout rqf-experiment leaves: <root>/<algo>-seed<k>/ and <root>/logs/<algo>-seed<k>.log.

Environment (set by CTest): RQF_REPORT."""

import csv
import glob
import os
import subprocess
import tempfile
import unittest

REPORT = os.environ["RQF_REPORT"]

EVAL_HEADER = ("round", "global_episode", "version", "episodes", "mean_return", "ci95", "stddev",
               "stable_fraction", "mean_length", "final_test", "phase")
CONFIG = """run {{ seed: {seed} }}
learner {{ algorithm: RQF }}
total_training_episodes: 200
evaluation {{ final_test_episodes: 10 }}
schedule {{ event {{ at_episode: 100 malfunction {{ agent: 0 active: true }} }} }}
"""


def write_run(directory, seed):
    """A finished 200-episode run: rounds at 50 and 150, final tests at 100 (phase 0) and 200 (phase 1)."""
    os.makedirs(directory)
    with open(os.path.join(directory, "run_id"), "w") as f:
        f.write(f"run-{seed}\n")
    with open(os.path.join(directory, "config.textproto"), "w") as f:
        f.write(CONFIG.format(seed=seed))
    rounds = [(50, False, 0), (100, True, 0), (150, False, 1), (200, True, 1)]
    with open(os.path.join(directory, "eval.csv"), "w", newline="") as f:
        writer = csv.writer(f)
        writer.writerow(EVAL_HEADER)
        for n, (episode, final, phase) in enumerate(rounds, 1):
            writer.writerow([n, episode, n, 10, 100.0 * seed + n, 5.0, 3.0, 0.9, 100, int(final), phase])


def report(*args):
    return subprocess.run([REPORT, *args], capture_output=True, text=True, timeout=120)


class ReportOfAnExperimentRootTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="rqf-report-glob-")
        self.root = os.path.join(self.tmp.name, "exp")
        for seed in (1, 2):
            write_run(os.path.join(self.root, f"rqf-seed{seed}"), seed)
        os.makedirs(os.path.join(self.root, "logs"))
        for seed in (1, 2):
            with open(os.path.join(self.root, "logs", f"rqf-seed{seed}.log"), "w") as f:
                f.write("rqf-launch: ...\n")
        with open(os.path.join(self.root, "spec.txt"), "w") as f:
            f.write("seeds: 1 2\n")

    def tearDown(self):
        self.tmp.cleanup()

    def test_the_readme_glob_reports_the_runs_and_skips_logs_with_a_note(self):
        out = os.path.join(self.tmp.name, "report")
        result = report("--runs", *sorted(glob.glob(os.path.join(self.root, "*"))), "--out", out)
        self.assertEqual(result.returncode, 0, result.stderr)
        logs = os.path.join(self.root, "logs")
        self.assertIn(f"rqf-report: note: skipped {logs} is not a run directory", result.stderr)
        self.assertIn(f"rqf-report: note: skipped {os.path.join(self.root, 'spec.txt')} is not a run directory "
                      "(it is not a directory)", result.stderr)
        self.assertIn("rqf-report: RQF: seeds [1, 2]", result.stdout)
        with open(os.path.join(out, "table1.csv"), newline="") as f:
            rows = {(r["algorithm"], r["phase"], r["metric"], r["reading"]): r for r in csv.DictReader(f)}
        # Final tests: round 2 of each seed before (102, 202), round 4 after (104, 204); reading (a) as eval.csv
        # holds them, reading (b) four times that (no learner.csv: the Ant 4x2's four agents).
        self.assertAlmostEqual(float(rows[("RQF", "before", "reward", "a")]["mean"]), 152.0)
        self.assertAlmostEqual(float(rows[("RQF", "after", "reward", "a")]["mean"]), 154.0)
        self.assertAlmostEqual(float(rows[("RQF", "after", "reward", "b")]["mean"]), 616.0)
        self.assertEqual(rows[("RQF", "before", "reward", "a")]["n_seeds"], "2")

    def test_a_glob_that_matches_no_run_exits_2(self):
        result = report("--runs", os.path.join(self.root, "logs"), os.path.join(self.root, "spec.txt"),
                        "--out", os.path.join(self.tmp.name, "never"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("logs is not a run directory", result.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.tmp.name, "never")))

    def test_a_path_that_does_not_exist_is_still_an_error_beside_runs(self):
        result = report("--runs", os.path.join(self.root, "rqf-seed1"), os.path.join(self.root, "rqf-sed2"),
                        "--out", os.path.join(self.tmp.name, "never"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("rqf-sed2: no such directory", result.stderr)

    def test_a_labelled_path_that_is_not_a_run_is_an_error(self):
        result = report("--runs", os.path.join(self.root, "rqf-seed1"), f"x={os.path.join(self.root, 'logs')}",
                        "--out", os.path.join(self.tmp.name, "never"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("logs is not a run directory", result.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
