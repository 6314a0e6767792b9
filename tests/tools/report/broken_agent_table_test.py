#!/usr/bin/python3
"""rqf-broken-agent-table against a hand computation: a fabricated run whose leg 1 breaks at episode 10, with
known learner.csv and eval.csv rows; the switch found at the graph change (and, with no graph change, at the
first applied target), the largest loss on each side of it, the broken agent's target gap and value, the final
tests and the greedy rounds after the malfunction; a run without learner.csv exits 2.

Environment (set by CTest): RQF_BROKEN_AGENT_TABLE."""

import csv
import os
import subprocess
import tempfile
import unittest

TABLE = os.environ["RQF_BROKEN_AGENT_TABLE"]

EVAL_HEADER = ("round", "global_episode", "version", "episodes", "mean_return", "ci95", "stddev",
               "stable_fraction", "mean_length", "final_test", "phase")
AGENTS = 4


def write_run(directory, graph_changes=True):
    """20 learner.csv rows at updates 100, 200, ..., 2000; the switch at update 1100 (row 11). Loss k before it,
    2k - 20 after (at most 10 before, 20 after: ratio 2); q_1 = 10 before, 30 - k after; target_max_1 = q_1 - 1
    after, q_1 + 5 before."""
    os.makedirs(directory)
    with open(os.path.join(directory, "run_id"), "w") as f:
        f.write("run-1\n")
    with open(os.path.join(directory, "config.textproto"), "w") as f:
        f.write("run { seed: 3 }\nlearner { algorithm: RQF }\ntotal_training_episodes: 20\n"
                "schedule { event { at_episode: 10 malfunction { agent: 1 mode: ZERO_ACTION } } }\n")
    header = ["updates", "env_steps", "loss"] + [f"{name}_{j}" for name in ("c", "q", "target_max", "applied")
                                                 for j in range(AGENTS)]
    with open(os.path.join(directory, "learner.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for k in range(1, 21):
            after = k >= 11
            q1 = 30.0 - k if after else 10.0
            c = [1.0, 0.1 if (after and graph_changes) else 1.0, 1.0, 1.0]
            q = [5.0, q1, 5.0, 5.0]
            target = [6.0, q1 - 1.0 if after else q1 + 5.0, 6.0, 6.0]
            applied = [0.0, 1.0 if after else 0.0, 0.0, 0.0]
            loss = 2.0 * k - 20.0 if after else float(k)
            w.writerow([100 * k, 1000 * k, loss] + c + q + target + applied)
    with open(os.path.join(directory, "eval.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(EVAL_HEADER)
        for n in range(1, 11):  # periodic rounds at episodes 2, 4, ..., 20: return 10 n, stable n / 10
            w.writerow([n, 2 * n, n, 5, 10.0 * n, 1, 1, n / 10, 10, 0, 0])
        w.writerow([11, 10, 6, 100, 95.0, 4.5, 1, 0.5, 10, 1, 0])  # the final test before the malfunction
        w.writerow([12, 20, 10, 100, 85.0, 3.5, 1, 0.75, 10, 1, 1])  # and after it


class BrokenAgentTableTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="rqf-broken-agent-")

    def tearDown(self):
        self.tmp.cleanup()

    def table(self, *runs):
        out_md = os.path.join(self.tmp.name, "t.md")
        out_csv = os.path.join(self.tmp.name, "t.csv")
        done = subprocess.run([TABLE, *[a for r in runs for a in ("--run", r)], "--out", out_md, "--csv-out",
                               out_csv], capture_output=True, text=True, timeout=60)
        if done.returncode != 0:
            return done.returncode, done.stderr, None
        with open(out_csv, newline="") as f:
            return 0, open(out_md).read(), list(csv.DictReader(f))

    def test_each_value_is_the_hand_computed_one(self):
        run = os.path.join(self.tmp.name, "rqf-seed3")
        write_run(run)
        code, md, rows = self.table(f"APPLIED_ALL={run}")
        self.assertEqual(code, 0, md)
        r = rows[0]
        self.assertEqual((r["algorithm"], r["seed"], r["broken_agent"]), ("RQF", "3", "1"))
        self.assertEqual((int(r["updates"]), int(r["switch_update"])), (2000, 1100))
        self.assertAlmostEqual(float(r["max_loss_before"]), 10.0)  # rows 1..10: loss k
        self.assertAlmostEqual(float(r["max_loss_after"]), 20.0)  # rows 11..20: 2k - 20
        self.assertAlmostEqual(float(r["loss_ratio"]), 2.0)
        self.assertAlmostEqual(float(r["gap_min"]), -1.0)  # target_max_1 - q_1 from the switch on
        self.assertAlmostEqual(float(r["gap_max"]), -1.0)
        self.assertAlmostEqual(float(r["q_at_switch"]), 19.0)  # 30 - 11
        self.assertAlmostEqual(float(r["q_at_end"]), 10.0)  # 30 - 20
        self.assertAlmostEqual(float(r["final_before_return"]), 95.0)
        self.assertAlmostEqual(float(r["final_before_ci95"]), 4.5)
        self.assertAlmostEqual(float(r["final_after_stable"]), 0.75)
        self.assertEqual(int(r["rounds_after"]), 5)  # episodes 12..20
        self.assertAlmostEqual(float(r["return_after"]), 80.0)  # mean of 60..100
        self.assertAlmostEqual(float(r["stable_after"]), 0.8)
        self.assertIn("| APPLIED_ALL | RQF | 3 | ", md)
        self.assertIn("| +95.0 ± 4.5, stable 0.50 | +85.0 ± 3.5, stable 0.75 |", md)

    def test_without_a_graph_change_the_switch_is_the_first_applied_target(self):
        run = os.path.join(self.tmp.name, "rqf-seed3")
        write_run(run, graph_changes=False)
        code, _, rows = self.table(f"x={run}")
        self.assertEqual(code, 0)
        self.assertEqual(int(rows[0]["switch_update"]), 1100)

    def test_a_run_without_learner_csv_is_bad_input(self):
        run = os.path.join(self.tmp.name, "rqf-seed3")
        write_run(run)
        os.remove(os.path.join(run, "learner.csv"))
        code, stderr, _ = self.table(f"x={run}")
        self.assertEqual(code, 2)
        self.assertIn("no learner.csv", stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
