#!/usr/bin/python3
"""rqf-strength-table against a hand computation: fabricated run directories with known eval.csv, train.csv and
learner.csv rows; each metric (the last 5 rounds' stable fraction and return, the forward speed, the flips per
100 training episodes, the largest loss), the mean ± 95% t interval over two seeds of one arm, and
--up-to-episode reading a run as if it had stopped earlier.

Environment (set by CTest): RQF_STRENGTH_TABLE."""

import csv
import os
import subprocess
import tempfile
import unittest

TABLE = os.environ["RQF_STRENGTH_TABLE"]

EVAL_HEADER = ("round", "global_episode", "version", "episodes", "mean_return", "ci95", "stddev",
               "stable_fraction", "mean_length", "final_test", "phase")
TRAIN_HEADER = ("global_episode", "actor", "return", "length", "flipped", "r_stable", "r_forward", "r_control",
                "r_flip_penalty", "epsilon", "policy_version", "malfunction", "phase")


def write_run(directory, seed, algorithm, offset, final_test=None):
    """20 episodes of 10 steps; rounds every 2 episodes; the values shift by `offset` from seed to seed.
    final_test = (stable, return): a final-test row at episode 20 after the rounds."""
    os.makedirs(directory)
    with open(os.path.join(directory, "run_id"), "w") as f:
        f.write(f"run-{seed}\n")
    with open(os.path.join(directory, "config.textproto"), "w") as f:
        f.write(f"run {{ seed: {seed} }}\nlearner {{ algorithm: {algorithm} }}\ntotal_training_episodes: 20\n")
    with open(os.path.join(directory, "eval.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(EVAL_HEADER)
        for n in range(1, 11):  # rounds at episodes 2, 4, ..., 20: return 10 n + offset, stable n / 10
            w.writerow([n, 2 * n, n, 5, 10.0 * n + offset, 1, 1, n / 10, 10, 0, 0])
        if final_test is not None:
            w.writerow([11, 20, 10, 100, final_test[1], 1, 1, final_test[0], 10, 1, 0])
    with open(os.path.join(directory, "train.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(TRAIN_HEADER)
        for e in range(1, 21):  # forward reward e + offset over 10 steps; every 4th episode flips
            w.writerow([e, 0, 0.0, 10, int(e % 4 == 0), 0.1, float(e + offset), 0, 0, 0.1, e, 0, 0])
    with open(os.path.join(directory, "learner.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(("updates", "env_steps", "loss", "mean_q", "mean_abs_td"))
        for k in range(1, 21):  # a row after each episode's 10 env steps; loss k + offset
            w.writerow([k, 10 * k, float(k + offset), 1.0, 1.0])


class StrengthTableTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory(prefix="rqf-strength-")
        self.runs = {}
        for seed, offset, final in ((1, 0.0, (0.9, 150.0)), (2, 2.0, (0.8, 130.0))):
            path = os.path.join(self.tmp.name, f"rqf-seed{seed}")
            write_run(path, seed, "RQF", offset, final)
            self.runs[seed] = path
        self.iqf = os.path.join(self.tmp.name, "iqf-seed1")
        write_run(self.iqf, 1, "IQF", 0.0)

    def tearDown(self):
        self.tmp.cleanup()

    def rows(self, *extra):
        out_md = os.path.join(self.tmp.name, "t.md")
        out_csv = os.path.join(self.tmp.name, "t.csv")
        done = subprocess.run([TABLE, "--run", f"x={self.runs[1]}", f"x={self.runs[2]}", f"x={self.iqf}",
                               "--out", out_md, "--csv-out", out_csv, *extra], capture_output=True, text=True,
                              timeout=60)
        self.assertEqual(done.returncode, 0, done.stderr)
        with open(out_csv, newline="") as f:
            rows = list(csv.DictReader(f))
        with open(out_md) as f:
            return rows, f.read()

    def test_each_metric_is_the_hand_computed_one(self):
        rows, _ = self.rows()
        seed1 = rows[0]
        self.assertEqual(seed1["algorithm"], "RQF")
        self.assertAlmostEqual(float(seed1["stable"]), (0.6 + 0.7 + 0.8 + 0.9 + 1.0) / 5)  # rounds 6..10
        self.assertAlmostEqual(float(seed1["greedy_return"]), 80.0)  # mean of 60..100
        self.assertAlmostEqual(float(seed1["speed"]), sum(range(1, 21)) / 20 / 10)  # r_forward / length
        self.assertAlmostEqual(float(seed1["flips_per_100"]), 25.0)  # 5 of 20
        self.assertAlmostEqual(float(seed1["max_loss"]), 20.0)
        self.assertAlmostEqual(float(rows[1]["greedy_return"]), 82.0)

    def test_seeds_of_one_arm_are_summarised_with_a_t_interval_and_arms_apart(self):
        _, md = self.rows()
        # Returns 80 and 82: mean 81, half-width t(0.975, 1) * s / sqrt(2) = 12.706 * 1.4142 / 1.4142 = 12.7.
        self.assertIn("| x | RQF | 1, 2 | ", md)
        self.assertIn("81.0 ± 12.7", md)
        self.assertIn("| x | IQF | 1 | ", md)

    def test_the_final_test_is_read_apart_from_the_periodic_rounds_and_is_absent_where_a_run_had_none(self):
        rows, md = self.rows()
        self.assertAlmostEqual(float(rows[0]["final_stable"]), 0.9)
        self.assertAlmostEqual(float(rows[0]["final_return"]), 150.0)
        self.assertAlmostEqual(float(rows[0]["greedy_return"]), 80.0)  # the final test is not a periodic round
        self.assertEqual(rows[2]["final_stable"], "nan")  # the IQF run had no final test
        # Returns 150 and 130: mean 140, half-width 12.706 * 14.142 / 1.4142 = 127.1; stable 0.85 ± 0.64, whose t
        # interval [0.21, 1.49] is clipped at 1: a stable fraction is not above 1.
        self.assertIn("| 0.85 [0.21, 1.00] | 140.0 ± 127.1 |", md)
        self.assertTrue(md.rstrip().splitlines()[-1].endswith("| – | – |"), md)

    def test_up_to_an_episode_reads_the_run_as_if_it_had_stopped_there(self):
        rows, _ = self.rows("--up-to-episode", "10")
        seed1 = rows[0]
        self.assertEqual(int(seed1["last_episode"]), 10)
        self.assertAlmostEqual(float(seed1["greedy_return"]), 30.0)  # rounds 1..5: 10..50
        self.assertAlmostEqual(float(seed1["flips_per_100"]), 20.0)  # episodes 4 and 8 of 10
        self.assertAlmostEqual(float(seed1["max_loss"]), 10.0)
        self.assertEqual(int(seed1["updates"]), 10)


if __name__ == "__main__":
    unittest.main(verbosity=2)
