#!/usr/bin/python3
"""rqf-render on a real run (a smoke run of rqf-train, whose learner kept the policy of its pre-malfunction
final test): both phases render, each episode's printed return is the one played again without rendering,
the frame counts follow the real-time rule, the PNG frames are there, and usage errors exit 2. Skips, with
the reason, where no EGL context can be made.

Environment (set by CTest): RQF_TRAIN, RQF_RENDER, RQF_SOURCE_DIR."""

import math
import os
import re
import shutil
import subprocess
import tempfile
import unittest

TRAIN = os.environ.get("RQF_TRAIN", "")
RENDER = os.environ.get("RQF_RENDER", "")
SMOKE = os.path.join(os.environ.get("RQF_SOURCE_DIR", "."), "configs", "smoke.textproto")
EPISODE_LINE = re.compile(r"rqf-render: (before|after) episode (\d+): return (-?[\d.]+) over (\d+) steps.*"
                          r"\((\d+) frames\); without rendering (-?[\d.]+), the same")


def run(*argv, timeout=500):
    return subprocess.run(list(argv), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, timeout=timeout)


class RenderCliTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.work = tempfile.mkdtemp(prefix="rqf_render_cli_")
        cls.run_dir = os.path.join(cls.work, "run")
        trained = run(TRAIN, "--config", SMOKE, "--run-dir", cls.run_dir)
        if trained.returncode != 0:
            raise AssertionError(f"rqf-train failed:\n{trained.stderr[-3000:]}")

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.work, ignore_errors=True)

    def test_both_phases_render_with_the_returns_of_the_env_and_real_time_frame_counts(self):
        self.assertTrue(os.path.isfile(os.path.join(self.run_dir, "checkpoints", "phase-0-final.binpb")),
                        "the learner keeps the policy of the pre-malfunction final test")
        video = os.path.join(self.work, "both.mp4")
        frames = os.path.join(self.work, "frames")
        out = run(RENDER, "--run-dir", self.run_dir, "--phase", "both", "--episodes", "1", "--seed", "3",
                  "--width", "160", "--height", "120", "--fps", "20", "--out", video, "--frames", frames)
        if out.returncode == 1 and "EGL" in out.stderr:
            self.skipTest("no offscreen OpenGL here: " + out.stderr.strip().splitlines()[-1])
        self.assertEqual(out.returncode, 0, out.stderr[-3000:])
        episodes = EPISODE_LINE.findall(out.stdout)
        self.assertEqual([e[0] for e in episodes], ["before", "after"], out.stdout)
        total = 0
        for phase, _, ret, steps, n_frames, replayed in episodes:
            self.assertEqual(ret, replayed, phase)
            self.assertTrue(math.isfinite(float(ret)))
            # 20 fps with dt = 0.05 s: one frame per env step, plus the initial state.
            self.assertEqual(int(n_frames), int(steps) + 1, phase)
            total += int(n_frames)
        self.assertIn(f"wrote {video} ({total} frames, 160x120, 20 fps", out.stdout)
        self.assertGreater(os.path.getsize(video), 1000)
        pngs = sorted(f for f in os.listdir(frames) if f.endswith(".png"))
        self.assertEqual(len(pngs), total)
        with open(os.path.join(frames, pngs[0]), "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")

    def test_usage_errors_exit_2(self):
        self.assertEqual(run(RENDER, "--run-dir", self.run_dir).returncode, 2)  # nothing to write
        self.assertEqual(run(RENDER, "--out", "x.mp4").returncode, 2)  # no run
        self.assertEqual(run(RENDER, "--run-dir", self.run_dir, "--phase", "during", "--out", "x.mp4").returncode, 2)
        missing = os.path.join(self.work, "no-such-run")
        out = run(RENDER, "--run-dir", missing, "--out", os.path.join(self.work, "x.mp4"))
        self.assertEqual(out.returncode, 2)
        self.assertIn("no such directory", out.stderr)  # not "holds no policy"
        nothing = run(RENDER, "--run-dir", self.run_dir)
        self.assertIn("nothing to write", nothing.stderr)  # at once, before any rendering


if __name__ == "__main__":
    unittest.main(verbosity=2)
