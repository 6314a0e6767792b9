#!/usr/bin/python3
"""rqf-report on run directories made by real short runs: the smoke config through rqf-launch (real learner
and actor processes over DDS), RQF with seeds 1 and 2, IQF with seed 1. Checks that every output is written,
that Table I's numbers equal a recomputation from eval.csv done here, that Fig. 2's points are the seed means
of the periodic rounds, that one seed and an unfinished run are stated, and that bad input exits 2.

Environment (set by CTest): RQF_LAUNCH_BINARY, RQF_REPORT, RQF_SOURCE_DIR."""

import csv
import math
import os
import re
import shutil
import subprocess
import tempfile
import unittest

LAUNCH = os.environ["RQF_LAUNCH_BINARY"]
REPORT = os.environ["RQF_REPORT"]
SMOKE = os.path.join(os.environ["RQF_SOURCE_DIR"], "configs", "smoke.textproto")

# Student t 0.975 quantile with 1 degree of freedom, from a printed t table (two seeds -> 1 dof).
T975_DOF1 = 12.7062


def launch(run_dir, seed, algorithm, domain):
    result = subprocess.run(
        [LAUNCH, "--config", SMOKE, "--set", f"run.seed={seed}", "--set", f"learner.algorithm={algorithm}",
         "--run-dir", run_dir, "--dds-domain", str(domain), "--dds-prefix", f"rqfreport{domain}/",
         "--no-progress"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, timeout=180, text=True)
    if result.returncode != 0 or '"completed":true' not in result.stdout:
        raise RuntimeError(f"rqf-launch {run_dir} failed ({result.returncode}):\n{result.stdout[-3000:]}")


def report(*args):
    return subprocess.run([REPORT, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=120,
                          text=True)


def table1_cells(markdown):
    """Table I's Markdown -> {row label: [before reward, before stable, after reward, after stable]}: each number
    is read from its own row and column, never by searching the table for it (two cells may print the same
    mean)."""
    cells = {}
    for line in markdown.splitlines():
        if not line.startswith("| ") or line.startswith("| |"):
            continue  # not a row, or the header rows (their first cell is empty)
        row = [cell.strip() for cell in line.strip().strip("|").split("|")]
        if len(row) == 5:
            cells[row[0]] = row[1:]
    return cells


TABLE1_COLUMNS = {("before", "reward"): 0, ("before", "stable"): 1, ("after", "reward"): 2, ("after", "stable"): 3}


def eval_rows(run_dir):
    with open(os.path.join(run_dir, "eval.csv"), newline="") as f:
        return list(csv.DictReader(f))


class ReportTest(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.tmp = tempfile.mkdtemp(prefix="rqf-report-test-")
        cls.runs = {("RQF", 1): "rqf-seed1", ("RQF", 2): "rqf-seed2", ("IQF", 1): "iqf-seed1"}
        for i, ((algorithm, seed), name) in enumerate(cls.runs.items()):
            launch(os.path.join(cls.tmp, name), seed, algorithm, 71 + i)
        cls.out = os.path.join(cls.tmp, "report")
        cls.result = report("--runs", *[os.path.join(cls.tmp, n) for n in cls.runs.values()], "--out", cls.out)

    @classmethod
    def tearDownClass(cls):
        shutil.rmtree(cls.tmp, ignore_errors=True)

    def run_dir(self, algorithm, seed):
        return os.path.join(self.tmp, self.runs[(algorithm, seed)])

    def test_report_writes_figures_table_and_notes(self):
        self.assertEqual(self.result.returncode, 0, self.result.stderr)
        for name in ("fig2.png", "fig2.csv", "fig3.png", "table1.md", "table1.csv", "table1.png", "learner.png",
                     "learner.csv", "notes.txt", "claims.md", "claims.csv"):
            path = os.path.join(self.out, name)
            self.assertTrue(os.path.isfile(path), name)
            self.assertGreater(os.path.getsize(path), 100, name)
        for name in ("fig2.png", "fig3.png", "table1.png", "learner.png"):
            with open(os.path.join(self.out, name), "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", name)

    def test_table_numbers_equal_a_recomputation_from_eval_csv(self):
        with open(os.path.join(self.out, "table1.csv"), newline="") as f:
            table = {(r["algorithm"], r["phase"], r["metric"], r["reading"]): r for r in csv.DictReader(f)}
        with open(os.path.join(self.out, "table1.md")) as f:
            cells = table1_cells(f.read())
        columns = {"reward": "mean_return", "stable": "stable_fraction"}
        seeds_label = {"RQF": "RQF (ours, 2 seeds)", "IQF": "IQF (ours, 1 seed)"}
        # Reading (a): eval.csv's team return; (b): times the 4 agents (learner.csv's c_0..c_3); the stable
        # fraction is one value for both readings, printed in both rows.
        readings = {"a": (1, "reading (a): the team scalar per episode"),
                    "b": (4, "reading (b): summed over the 4 agents (×4)")}
        for algorithm, seeds in (("RQF", (1, 2)), ("IQF", (1,))):
            for phase_index, phase in ((0, "before"), (1, "after")):
                for metric, column in columns.items():
                    for reading, (factor, label) in readings.items():
                        scale = factor if metric == "reward" else 1
                        values = []
                        for seed in seeds:
                            tests = [r for r in eval_rows(self.run_dir(algorithm, seed))
                                     if r["final_test"] == "1" and int(r["phase"]) == phase_index]
                            self.assertEqual(len(tests), 1, f"{algorithm} seed {seed} {phase}: one final test")
                            values.append(scale * float(tests[0][column]))
                        row = table[(algorithm, phase, metric, reading if metric == "reward" else "a and b")]
                        printed = cells[f"{seeds_label[algorithm]}, {label}"][TABLE1_COLUMNS[(phase, metric)]]
                        mean = sum(values) / len(values)
                        self.assertAlmostEqual(float(row["mean"]), mean, places=6)
                        self.assertEqual(int(row["n_seeds"]), len(seeds))
                        if len(seeds) == 1:
                            self.assertEqual(row["ci95"], "")
                            self.assertEqual(printed, f"{mean:.2f} (1 seed, no CI)")
                            continue
                        sd = math.sqrt(sum((v - mean) ** 2 for v in values) / 1)
                        ci = T975_DOF1 * sd / math.sqrt(2)
                        self.assertAlmostEqual(float(row["ci95"]), ci, delta=1e-4 * max(1.0, ci))
                        # The Markdown rounds to 2 decimals; T975_DOF1 has 6 digits, so compare the printed
                        # interval within that precision rather than as a string (311.525 rounds either way).
                        if metric == "reward":
                            interval = re.fullmatch(r"(-?[0-9.]+) ± ([0-9.]+)", printed)
                            self.assertIsNotNone(interval, f"{algorithm} {phase} {metric}: {printed!r}")
                            self.assertAlmostEqual(float(interval.group(1)), mean, delta=0.006 + 1e-6 * abs(mean))
                            self.assertAlmostEqual(float(interval.group(2)), ci, delta=0.006 + 1e-4 * ci)
                        else:  # a fraction: the t interval clipped to [0, 1], as "mean [low, high]"
                            interval = re.fullmatch(r"([0-9.]+) \[([0-9.]+), ([0-9.]+)\]", printed)
                            self.assertIsNotNone(interval, f"{algorithm} {phase} {metric}: {printed!r}")
                            self.assertAlmostEqual(float(interval.group(1)), mean, delta=0.006)
                            self.assertAlmostEqual(float(interval.group(2)), max(0.0, mean - ci), delta=0.006)
                            self.assertAlmostEqual(float(interval.group(3)), min(1.0, mean + ci), delta=0.006)

    def test_the_claims_pair_the_seeds_both_groups_have(self):
        with open(os.path.join(self.out, "claims.csv"), newline="") as f:
            rows = {(r["comparison"], r["phase"], r["metric"], r["reading"]): r for r in csv.DictReader(f)}
        for phase_index, phase in ((0, "before"), (1, "after")):
            finals = {}
            for algorithm in ("RQF", "IQF"):
                [test] = [r for r in eval_rows(self.run_dir(algorithm, 1))
                          if r["final_test"] == "1" and int(r["phase"]) == phase_index]
                finals[algorithm] = float(test["mean_return"])
            for reading, factor in (("a", 1), ("b", 4)):
                row = rows[("RQF-IQF", phase, "reward", reading)]
                self.assertEqual(row["seeds"], "1")  # IQF ran seed 1 only: RQF's seed 2 has no pair
                self.assertAlmostEqual(float(row["mean"]), factor * (finals["RQF"] - finals["IQF"]), places=4)
                self.assertEqual((row["ci95"], row["verdict"]), ("", "one seed: no interval"))

    def test_table_carries_the_papers_numbers(self):
        with open(os.path.join(self.out, "table1.md")) as f:
            cells = table1_cells(f.read())
        self.assertEqual(cells["IQF (paper, 3 runs)"], ["566.43 ± 15.64", "0.98 ± 0.00", "380.76 ± 217.52",
                                                        "0.87 ± 0.08"])
        self.assertEqual(cells["RQF (paper, 3 runs)"], ["663.74 ± 48.24", "0.87 ± 0.05", "732.63 ± 51.19",
                                                        "0.88 ± 0.05"])

    def test_fig2_points_are_seed_means_of_the_periodic_rounds(self):
        with open(os.path.join(self.out, "fig2.csv"), newline="") as f:
            rows = list(csv.DictReader(f))
        # The final tests are markers of their own (final_test 1), at the seeds' mean episode of each phase's test.
        finals = [r for r in rows if r["final_test"] == "1"]
        self.assertEqual(len({r["algorithm"] for r in finals}), len({r["algorithm"] for r in rows}))
        points = {(r["algorithm"], int(r["global_episode"])): r for r in rows if r["final_test"] == "0"}
        by_episode = {}
        for seed in (1, 2):
            for r in eval_rows(self.run_dir("RQF", seed)):
                if r["final_test"] == "0":
                    by_episode.setdefault(int(r["global_episode"]), []).append(float(r["mean_return"]))
        self.assertTrue(by_episode)
        for episode, values in by_episode.items():
            point = points[("RQF", episode)]
            self.assertAlmostEqual(float(point["mean_return"]), sum(values) / len(values), places=5)
            self.assertEqual(int(point["n_seeds"]), len(values))
        self.assertFalse([k for k in points if k[0] == "RQF" and k[1] not in by_episode])

    def test_one_seed_and_too_few_seeds_are_stated(self):
        with open(os.path.join(self.out, "notes.txt")) as f:
            notes = f.read()
        self.assertIn("IQF: 1 seed(s) [1], the paper has 3 runs; no confidence interval with one seed", notes)
        self.assertIn("RQF: 2 seed(s) [1, 2], the paper has 3 runs", notes)
        self.assertIn("final test before the malfunction has 10 episodes (the paper: 1000)", notes)
        # The smoke config's batch is not the paper's: the report says so rather than passing for it.
        self.assertIn("RQF: learner.batch_size = 128 in every run (the paper's: 512)", notes)

    def test_an_unfinished_run_is_stated_not_hidden(self):
        # The first rounds of a real run, as a run stopped early leaves them: no end line in learner.log.
        partial = os.path.join(self.tmp, "rqf-partial")
        shutil.copytree(self.run_dir("RQF", 2), partial)
        rows = eval_rows(partial)[:2]
        with open(os.path.join(partial, "eval.csv"), "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0].keys()))
            w.writeheader()
            w.writerows(rows)
        with open(os.path.join(partial, "learner.log")) as f:
            log = [line for line in f if "the run is complete" not in line]
        with open(os.path.join(partial, "learner.log"), "w") as f:
            f.writelines(log)
        out = os.path.join(self.tmp, "report-partial")
        result = report("--runs", self.run_dir("RQF", 1), partial, "--out", out)
        self.assertEqual(result.returncode, 0, result.stderr)
        with open(os.path.join(out, "table1.md")) as f:
            markdown = f.read()
        self.assertIn(f"RQF-seed2 ({partial}) is not complete: eval data up to episode 40 of 80", markdown)
        self.assertIn("RQF-seed2: no final test after the malfunction; Table I leaves it out", markdown)
        self.assertIn("missing data", result.stdout)

    def test_a_directory_that_is_not_a_run_dir_exits_2(self):
        result = report("--runs", self.tmp, "--out", os.path.join(self.tmp, "never"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("is not a run directory", result.stderr)
        self.assertFalse(os.path.exists(os.path.join(self.tmp, "never")))
        result = report("--runs", os.path.join(self.tmp, "no-such-dir"))
        self.assertEqual(result.returncode, 2)
        self.assertIn("no such directory", result.stderr)

    def test_the_same_algorithm_and_seed_twice_exits_2(self):
        result = report("--runs", self.run_dir("RQF", 1), self.run_dir("RQF", 1), "--out", self.tmp)
        self.assertEqual(result.returncode, 2)
        self.assertIn("are both RQF seed 1", result.stderr)

    def test_the_ablation_table_row_equals_a_recomputation_from_the_runs_csvs(self):
        ablation = os.path.join(os.path.dirname(REPORT), "rqf-ablation-table")
        md, table_csv = os.path.join(self.tmp, "ablation.md"), os.path.join(self.tmp, "ablation.csv")
        result = subprocess.run([ablation, "--run", f"huber=1={self.run_dir('RQF', 1)}",
                                 f"iqf={self.run_dir('IQF', 1)}", "--out", md, "--csv-out", table_csv],
                                capture_output=True, text=True, timeout=120)
        self.assertEqual(result.returncode, 0, result.stderr)
        with open(table_csv, newline="") as f:
            rows = {r["label"]: r for r in csv.DictReader(f)}
        self.assertEqual(list(rows), ["huber=1", "iqf"])  # a label may hold "="
        with open(os.path.join(self.run_dir("RQF", 1), "learner.csv"), newline="") as f:
            learner = list(csv.DictReader(f))
        self.assertEqual(int(rows["huber=1"]["updates"]), int(learner[-1]["updates"]))
        self.assertAlmostEqual(float(rows["huber=1"]["max_loss"]), max(float(r["loss"]) for r in learner),
                               delta=1e-5 * max(float(r["loss"]) for r in learner))
        periodic = [r for r in eval_rows(self.run_dir("RQF", 1)) if r["final_test"] in ("0", "false")][-5:]
        if periodic:
            expected = sum(float(r["mean_return"]) for r in periodic) / len(periodic)
            self.assertAlmostEqual(float(rows["huber=1"]["mean_greedy_return_last_rounds"]), expected, places=3)
        with open(md) as f:
            self.assertIn("| huber=1 |", f.read())
        # The smoke config is not the paper's: its departures are named, not hidden.
        self.assertIn("learner.batch_size = 128", rows["iqf"]["departures"])

    def test_the_ablation_table_refuses_a_run_without_a_label(self):
        ablation = os.path.join(os.path.dirname(REPORT), "rqf-ablation-table")
        result = subprocess.run([ablation, "--run", self.run_dir("RQF", 1), "--out", os.path.join(self.tmp, "x.md")],
                                capture_output=True, text=True, timeout=120)
        self.assertEqual(result.returncode, 2)
        self.assertIn("expected LABEL=RUN_DIR", result.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
