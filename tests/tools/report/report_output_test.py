#!/usr/bin/python3
"""What rqf-report writes and says (issue 22, item 15), over fabricated run directories (report_runs_glob_test's):
without --out it writes into <run>/report or the runs' common parent's report/, never the working directory;
config differences from the paper are not called missing data, nor is a final test of another length than the
paper's; an --out that is a file is refused in one line with exit code 2; Table I gives both readings of the
paper's team reward; Fig. 2 marks the final tests; a Fig. 3 that cannot be drawn (no trajectories/ kept) is said
on stdout, not only in notes.txt.

Environment (set by CTest): RQF_REPORT."""

import csv
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from report_runs_glob_test import REPORT, write_run  # noqa: E402


def report(*args, cwd=None):
    return subprocess.run([REPORT, *args], capture_output=True, text=True, timeout=120, cwd=cwd)


class ReportOutputTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="rqf-report-out-")
        self.root = os.path.join(self.tmp.name, "exp")
        self.runs = [os.path.join(self.root, f"rqf-seed{seed}") for seed in (1, 2)]
        for seed, run in zip((1, 2), self.runs):
            write_run(run, seed)
            config = os.path.join(run, "config.textproto")
            with open(config) as f:
                text = f.read()
            with open(config, "w") as f:  # a setting that differs from the paper's (0.99)
                f.write(text.replace("learner { algorithm: RQF }", "learner { algorithm: RQF gamma: 0.95 }"))
        self.cwd = os.path.join(self.tmp.name, "cwd")
        os.makedirs(self.cwd)

    def tearDown(self):
        self.tmp.cleanup()

    def test_without_out_several_runs_are_reported_into_their_common_parent_and_one_into_its_own(self):
        result = report("--runs", *self.runs, cwd=self.cwd)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertEqual(os.listdir(self.cwd), [], "nothing in the working directory")
        self.assertTrue(os.path.isfile(os.path.join(self.root, "report", "table1.md")))
        self.assertIn(f"to {os.path.join(self.root, 'report')}", result.stdout)
        result = report("--runs", self.runs[0], cwd=self.cwd)
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertTrue(os.path.isfile(os.path.join(self.runs[0], "report", "fig2.png")))
        self.assertEqual(os.listdir(self.cwd), [])
        help_text = report("--help").stdout
        self.assertIn("RUN/report", help_text)

    def test_config_differences_are_not_called_missing_data(self):
        result = report("--runs", *self.runs, "--out", os.path.join(self.tmp.name, "out"))
        self.assertEqual(result.returncode, 0, result.stderr)
        lines = result.stdout.splitlines()
        differs = [line for line in lines if line.startswith("rqf-report: differs from the paper: RQF: ")]
        self.assertTrue(differs, result.stdout)
        missing = [line for line in lines if line.startswith("rqf-report: missing data: ")]
        self.assertTrue(missing, "two seeds of three, 10-episode final tests")
        self.assertFalse([line for line in missing if "the paper's:" in line or "not the paper's" in line], missing)

    def test_a_final_test_shorter_than_the_papers_is_a_difference_from_the_paper_not_missing_data(self):
        result = report("--runs", *self.runs, "--out", os.path.join(self.tmp.name, "out"))
        self.assertEqual(result.returncode, 0, result.stderr)
        lines = result.stdout.splitlines()
        self.assertIn("rqf-report: differs from the paper: RQF-seed1: the final test before the malfunction has 10 "
                      "episodes (the paper: 1000)", lines)
        self.assertFalse([line for line in lines if line.startswith("rqf-report: missing data: ")
                          and "episodes (the paper:" in line], result.stdout)

    def test_an_out_that_is_a_file_is_refused_in_one_line_with_exit_code_2(self):
        existing = os.path.join(self.tmp.name, "report.md")
        with open(existing, "w") as f:
            f.write("kept\n")
        for out in (existing, os.path.join(existing, "sub")):
            result = report("--runs", *self.runs, "--out", out)
            self.assertEqual(result.returncode, 2, result.stderr)
            self.assertEqual(len(result.stderr.splitlines()), 1, result.stderr)
            self.assertTrue(result.stderr.startswith(f"rqf-report: --out {out}: "), result.stderr)
            self.assertNotIn("Traceback", result.stderr)
        self.assertIn("exists and is not a directory", report("--runs", *self.runs, "--out", existing).stderr)
        with open(existing) as f:
            self.assertEqual(f.read(), "kept\n", "the file is left as it was")

    def test_table1_gives_our_team_reward_in_both_readings(self):
        out = os.path.join(self.tmp.name, "out")
        self.assertEqual(report("--runs", *self.runs, "--out", out).returncode, 0)
        with open(os.path.join(out, "table1.md")) as f:
            rows = {cells[0]: cells[1:] for cells in
                    ([c.strip() for c in line.strip().strip("|").split("|")] for line in f if line.startswith("| R"))}
        # Final tests 102 and 202 before the malfunction (mean 152, t interval 12.706 * 70.71 / 1.414 = 635.3);
        # these runs keep no learner.csv, so reading (b) takes the Ant 4x2's four agents: 608 +- 2541.2.
        self.assertEqual(rows["RQF (ours, 2 seeds), reading (a): the team scalar per episode"][0], "152.00 ± 635.31")
        self.assertEqual(rows["RQF (ours, 2 seeds), reading (b): summed over the 4 agents (×4)"][0],
                         "608.00 ± 2541.24")
        self.assertEqual(rows["RQF (paper, 3 runs)"][0], "663.74 ± 48.24")
        self.assertEqual(rows["RQF: which reading puts ours inside the paper's 95% interval"][0], "neither reading")

    def test_fig2_marks_each_phases_final_test_at_its_episode(self):
        out = os.path.join(self.tmp.name, "out")
        self.assertEqual(report("--runs", *self.runs, "--out", out).returncode, 0)
        with open(os.path.join(out, "fig2.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
        finals = [(r["global_episode"], float(r["mean_return"]), r["n_seeds"]) for r in rows if r["final_test"] == "1"]
        # Rounds 2 (episode 100, phase 0) and 4 (episode 200, phase 1): 100 * seed + round, over seeds 1 and 2.
        self.assertEqual(finals, [("100", 152.0, "2"), ("200", 154.0, "2")])
        periodic = [r["global_episode"] for r in rows if r["final_test"] == "0"]
        self.assertEqual(periodic, ["50", "150"])

    def test_a_fig3_without_kept_trajectories_is_said_on_stdout(self):
        result = report("--runs", *self.runs, "--out", os.path.join(self.tmp.name, "out"))
        self.assertEqual(result.returncode, 0, result.stderr)
        self.assertIn("rqf-report: missing data: Fig. 3 (a): RQF has no kept trajectories before the malfunction: "
                      "none of its 2 run directories has a trajectories/ folder", result.stdout)


if __name__ == "__main__":
    unittest.main(verbosity=2)
