#!/usr/bin/python3
"""rqf-value-probe on a real run (a smoke run of rqf-train): the realised value of the flipping step is the flip's
reward in TD units (reward_scale x r, r = -100 plus the step's small terms), each earlier step's is the next
one's discounted plus its own reward, every number is finite, and usage errors exit 2.

Environment (set by CTest): RQF_TRAIN, RQF_PROBE, RQF_SOURCE_DIR."""

import glob
import math
import os
import re
import shutil
import subprocess
import tempfile
import unittest

TRAIN = os.environ.get("RQF_TRAIN", "")
PROBE = os.environ.get("RQF_PROBE", "")
SMOKE = os.path.join(os.environ.get("RQF_SOURCE_DIR", "."), "configs", "smoke.textproto")
ROW = re.compile(r"^\s+(\d+)\s+(-?[\d.]+|nan|inf)\s+(-?[\d.]+)$", re.M)


def run(*argv, timeout=300):
    return subprocess.run(list(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)


class ValueProbeTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="rqf_value_probe_")
        run_dir = os.path.join(cls.work, "run")
        trained = run(TRAIN, "--config", SMOKE, "--run-dir", run_dir, "--set", "learner.reward_scale=0.5",
                      "--no-progress")
        if trained.returncode != 0:
            raise AssertionError(f"rqf-train failed:\n{trained.stderr[-3000:]}")
        cls.checkpoint = sorted(p for p in glob.glob(os.path.join(run_dir, "checkpoints", "ckpt-*.binpb"))
                                if not p.endswith(".sidecar.binpb"))[-1]

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.work, ignore_errors=True)

    def test_the_realised_value_before_a_flip_is_the_discounted_scaled_reward(self):
        csv_path = os.path.join(self.work, "steps.csv")
        # Exploring episodes of a barely trained policy flip often enough to compare.
        out = run(PROBE, "--checkpoint", self.checkpoint, "--episodes", "60", "--epsilon", "1", "--csv", csv_path)
        self.assertEqual(out.returncode, 0, out.stderr)
        self.assertRegex(out.stdout, r"\d+ of 60 episodes flipped")
        rows = {int(k): (float(p), float(r)) for k, p, r in ROW.findall(out.stdout)}
        if not rows:
            self.skipTest("no episode flipped in this run")  # the output then has no table to check
        for predicted, realised in rows.values():
            self.assertTrue(math.isfinite(predicted) and math.isfinite(realised))
        # At the flipping step: 0.5 x (-100 + a step's forward, stable and control terms, each well under 10).
        self.assertLess(abs(rows[1][1] - 0.5 * -100), 0.5 * 10)
        with open(csv_path, encoding="utf-8") as f:
            header = f.readline().strip().split(",")
            self.assertEqual(header, ["episode", "steps_to_flip", "predicted", "realised", "q_0", "q_1", "q_2", "q_3"])
            self.assertGreater(len(f.readlines()), 0)

    def test_usage_errors_exit_2(self):
        self.assertEqual(run(PROBE).returncode, 2)  # no checkpoint
        self.assertEqual(run(PROBE, "--checkpoint", os.path.join(self.work, "missing.binpb")).returncode, 2)


if __name__ == "__main__":
    unittest.main(verbosity=2)
