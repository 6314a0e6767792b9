#!/usr/bin/python3
"""rqf-bench-replay, tiny: two small replays, one round of two calls each. The JSON line must hold a row per
capacity with finite, positive times; the values are not checked, since the machine may be loaded. Also: --help
exits 0, a bad flag exits 2.

Environment (set by CTest): RQF_BENCH_REPLAY."""

import json
import math
import os
import subprocess
import unittest

BENCH = os.environ["RQF_BENCH_REPLAY"]


class BenchReplayTest(unittest.TestCase):
    def test_help_and_usage_errors(self):
        help_run = subprocess.run([BENCH, "--help"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                  timeout=30)
        self.assertEqual(help_run.returncode, 0)
        self.assertIn("--capacities", help_run.stdout)
        for bad in (["--no-such-flag"], ["--batch", "0"]):
            run = subprocess.run([BENCH, *bad], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 timeout=30)
            self.assertEqual(run.returncode, 2, bad)

    def test_a_tiny_run_prints_one_row_per_capacity(self):
        run = subprocess.run([BENCH, "--capacities", "300", "2000", "--rounds", "1", "--samples", "2"],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=60)
        self.assertEqual(run.returncode, 0, run.stderr)
        result = json.loads(run.stdout.strip().splitlines()[-1])
        self.assertEqual(result["bench"], "replay")
        self.assertEqual([row["capacity"] for row in result["rows"]], [300, 2000])
        for row in result["rows"]:
            self.assertTrue(math.isfinite(row["sample_ms"]) and row["sample_ms"] > 0, row)
            self.assertGreater(row["memory_mb"], 0)
        for key in ("cpu_model", "cpu_isa", "build_isa"):
            self.assertIsInstance(result[key], str)


if __name__ == "__main__":
    unittest.main()
