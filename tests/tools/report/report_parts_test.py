#!/usr/bin/python3
"""The report's parts that need no run: the text-format reader, the Student t interval, the learner
diagnostics, the departures from the paper's settings, the recovery time, the paired claims and the grouping
of runs."""

import csv
import os
import subprocess
import sys
import tempfile
import unittest

sys.path.insert(0, os.environ.get("RQF_REPORT_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..",
                                                                 "tools", "report")))

import claims  # noqa: E402
import learner_curves  # noqa: E402
import paper_settings  # noqa: E402
import recovery  # noqa: E402
import run_data  # noqa: E402
import run_groups  # noqa: E402
import seed_statistics  # noqa: E402
import textproto  # noqa: E402


class TextprotoTest(unittest.TestCase):
    def test_nested_messages_lists_strings_and_enums_are_read(self):
        msg = textproto.parse('# c\nrun { name: "a \\"b\\"" seed: 7 }\nnetwork { hidden_sizes: [64, 64] '
                              'activation: TANH }\nx: 1e-08\nschedule { event { at_episode: 40 } '
                              'event { at_episode: 50 } }\nflag: true')
        self.assertEqual(msg.path("run.name"), 'a "b"')
        self.assertEqual(msg.path("run.seed"), 7)
        self.assertEqual(msg.path("network.hidden_sizes"), 64)
        self.assertEqual(msg.first("network")["hidden_sizes"], [64, 64])
        self.assertEqual(msg.path("network.activation"), "TANH")
        self.assertEqual(msg.first("x"), 1e-08)
        self.assertEqual([e.first("at_episode") for e in msg.path("schedule")["event"]], [40, 50])
        self.assertIs(msg.first("flag"), True)
        self.assertEqual(msg.path("learner.algorithm", "RQF"), "RQF")

    def test_unbalanced_braces_are_an_error(self):
        with self.assertRaises(textproto.TextprotoError):
            textproto.parse("run { seed: 1")
        with self.assertRaises(textproto.TextprotoError):
            textproto.parse("run: ")


class StudentTTest(unittest.TestCase):
    def test_quantiles_match_the_printed_t_table(self):
        for dof, printed in ((1, 12.706), (2, 4.303), (4, 2.776), (30, 2.042)):
            self.assertAlmostEqual(seed_statistics.student_t_quantile(0.975, dof), printed, places=3)

    def test_three_seeds_give_the_t_interval_and_one_seed_none(self):
        mean, ci, n = seed_statistics.mean_ci95([1.0, 2.0, 3.0])
        self.assertEqual((mean, n), (2.0, 3))
        self.assertAlmostEqual(ci, 4.3027 * 1.0 / 3 ** 0.5, places=3)
        self.assertEqual(seed_statistics.mean_ci95([5.0]), (5.0, None, 1))


def write_learner_csv(path, rows, per_agent=False):
    """rows: (updates, loss, mean_q, c_0) -> a learner.csv with the learner's column names; per_agent adds
    q_j = mean_q, target_max_j = mean_q + updates / 100 and greedy_a2_j = (j + 1) / 4 for the two agents."""
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["updates", "env_steps", "loss", "mean_q", "mean_abs_td", "grad_norm", "c_0", "c_1"]
                   + (["q_0", "q_1", "target_max_0", "target_max_1", "greedy_a2_0", "greedy_a2_1"]
                      if per_agent else []))
        for updates, loss, mean_q, c0 in rows:
            extra = [mean_q, mean_q, mean_q + updates / 100, mean_q + updates / 100, 0.25, 0.5] if per_agent else []
            w.writerow([updates, updates * 10, loss, mean_q, loss ** 0.5, 1.0, c0, 0.25] + extra)


class FakeRun:
    def __init__(self, name, config_text):
        self.name = name
        self.config = textproto.parse(config_text)


class PaperSettingNotesTest(unittest.TestCase):
    def test_the_papers_settings_give_no_note_and_absent_fields_count_as_the_defaults(self):
        runs = [FakeRun("RQF-seed1", "learner { gamma: 0.99 batch_size: 512 }"), FakeRun("RQF-seed2", "")]
        self.assertEqual(paper_settings.paper_setting_notes("RQF", runs), [])

    def test_a_value_all_runs_share_is_one_line_and_others_name_the_runs(self):
        runs = [FakeRun("RQF-seed1", "learner { gamma: 0.95 tau: 0.05 }"),
                FakeRun("RQF-seed2", "learner { gamma: 0.95 }")]
        self.assertEqual(paper_settings.paper_setting_notes("RQF", runs),
                         ["RQF: learner.gamma = 0.95 in every run (the paper's: 0.99)",
                          "RQF-seed1: learner.tau = 0.05 (the paper's: 0.01)"])


class DeparturesTest(unittest.TestCase):
    def test_the_paper_config_departs_in_nothing(self):
        self.assertEqual(paper_settings.departures(textproto.parse("learner { loss: SQUARED target: MAX }")), [])

    def test_each_stabiliser_is_named_with_its_qualifying_field(self):
        config = textproto.parse("learner { loss: HUBER target: TOP_FRACTION_MEAN top_fraction: 0.05 "
                                 "max_gradient_norm: 10 gamma: 0.95 } "
                                 "exploration { epsilon_schedule: INVERSE_POWER }")
        self.assertEqual(paper_settings.departures(config),
                         ["learner.gamma = 0.95", "learner.loss = HUBER (huber_delta 1.0)",
                          "learner.target = TOP_FRACTION_MEAN (top_fraction 0.05)", "learner.max_gradient_norm = 10",
                          "exploration.epsilon_schedule = INVERSE_POWER (inverse_power 5)"])

    def test_the_notes_say_when_a_group_is_not_the_papers_method(self):
        runs = [FakeRun("RQF-seed1", "learner { loss: HUBER }"), FakeRun("RQF-seed2", "learner { loss: HUBER }")]
        self.assertEqual(paper_settings.paper_setting_notes("RQF", runs),
                         ["RQF: not the paper's method in every run: learner.loss = HUBER (huber_delta 1.0)"])


class FakeRound:
    def __init__(self, episode, mean_return):
        self.round = episode // 100
        self.global_episode = episode
        self.mean_return = mean_return
        self.final_test = False


class FakeEvalRun:
    def __init__(self, seed, malfunction, returns):
        self.seed = seed
        self.malfunctions = [malfunction] if malfunction is not None else []
        self.rounds = [FakeRound(e, r) for e, r in returns]

    def periodic_rounds(self):
        return self.rounds


class RecoveryTest(unittest.TestCase):
    # Level 100 over episodes 500..900 (the 500 before the malfunction at 1000); threshold 80.
    BEFORE = [(400, 0.0), (500, 90.0), (600, 100.0), (700, 110.0), (800, 100.0), (900, 100.0)]

    def test_recovery_is_the_first_round_whose_three_round_mean_regains_80_percent(self):
        run = FakeEvalRun(1, 1000, self.BEFORE + [(1100, 10.0), (1200, 60.0), (1300, 90.0), (1400, 95.0),
                                                  (1500, 100.0)])
        rec = recovery.recovery(run)
        self.assertAlmostEqual(rec.level, 100.0)
        self.assertAlmostEqual(rec.threshold, 80.0)
        # Windows: [10] 10, [10, 60] 35, [10, 60, 90] 53.3, [60, 90, 95] 81.7 >= 80 at episode 1400.
        self.assertEqual(rec.episodes, 400)

    def test_a_negative_level_must_be_regained_within_20_percent_of_its_size(self):
        run = FakeEvalRun(1, 1000, [(900, -50.0), (1100, -61.0), (1200, -59.0), (1300, -60.0)])
        rec = recovery.recovery(run)
        self.assertAlmostEqual(rec.threshold, -60.0)
        self.assertEqual(rec.episodes, 200)  # windows [-61] -61, [-61, -59] -60 >= -60 at episode 1200

    def test_a_run_that_never_regains_it_is_not_recovered_and_one_without_malfunction_has_no_data(self):
        self.assertIsNone(recovery.recovery(FakeEvalRun(1, 1000, self.BEFORE + [(1100, 10.0)])).episodes)
        self.assertIsNone(recovery.recovery(FakeEvalRun(1, None, self.BEFORE)))

    def test_the_table_gives_the_mean_over_recovered_seeds_and_counts_them(self):
        runs = [FakeEvalRun(1, 1000, self.BEFORE + [(1100, 100.0)]), FakeEvalRun(2, 1000, self.BEFORE + [(1100, 0.0)])]
        with tempfile.TemporaryDirectory() as tmp:
            lines = recovery.write_recovery({"RQF": runs}, os.path.join(tmp, "r.md"), os.path.join(tmp, "r.csv"))
            with open(os.path.join(tmp, "r.csv")) as f:
                rows = list(csv.DictReader(f))
        self.assertIn("| RQF | 100 (1 seed, no CI) | 1 of 2 | seed 1: 100, seed 2: not recovered |", lines)
        self.assertEqual([r["status"] for r in rows], ["recovered", "not recovered"])

    def test_the_interval_of_a_recovery_time_is_clipped_at_zero(self):
        # Recoveries of 100, 500 and 100 episodes: mean 233, t interval +- 574, which would reach -341.
        after = {1: [(1100, 100.0)], 2: [(1100, 0.0), (1200, 0.0), (1300, 0.0), (1400, 0.0), (1500, 500.0)],
                 3: [(1100, 100.0)]}
        runs = [FakeEvalRun(seed, 1000, self.BEFORE + after[seed]) for seed in (1, 2, 3)]
        with tempfile.TemporaryDirectory() as tmp:
            lines = recovery.write_recovery({"IQF": runs}, os.path.join(tmp, "r.md"), os.path.join(tmp, "r.csv"))
        self.assertIn("| IQF | 233 [0, 807] | 3 of 3 | seed 1: 100, seed 2: 500, seed 3: 100 |", lines)
        self.assertEqual(recovery.recovery_cell(300.0, 50.0), "300 [250, 350]")


class FakeFinalTest:
    def __init__(self, mean_return, stable_fraction):
        self.mean_return, self.stable_fraction = mean_return, stable_fraction


class FakeTestedRun:
    """A run with final tests {phase: (mean_return, stable_fraction)}; a phase left out has none."""

    def __init__(self, seed, tests):
        self.seed = seed
        self.tests = {phase: FakeFinalTest(*t) for phase, t in tests.items()}

    def final_test(self, phase):
        return self.tests.get(phase)


class ClaimsTest(unittest.TestCase):
    def groups(self):
        # RQF - IQF before: +10, +20, +30 (mean 20, t interval 4.303 * 10 / sqrt(3) = 24.8: includes 0);
        # after: +50, +60, +70 (mean 60 +- 24.8: RQF above at 95%). SUM lacks seed 3 and its test after in seed 2.
        return {
            "IQF": [FakeTestedRun(s, {0: (b, 0.5), 1: (a, 0.9)}) for s, b, a in ((1, 0, 0), (2, 0, 0), (3, -20, 10))],
            "RQF": [FakeTestedRun(s, {0: (b, 0.6), 1: (a, 0.8)}) for s, b, a in ((1, 10, 50), (2, 20, 60), (3, 10, 80))],
            "SUM": [FakeTestedRun(1, {0: (30, 0.6), 1: (40, 0.8)}), FakeTestedRun(2, {0: (25, 0.6)})],
        }

    def find(self, diffs, second, phase, metric):
        [d] = [d for d in diffs if d.second == second and d.phase == phase and d.metric == metric]
        return d

    def test_differences_are_paired_by_seed_and_the_interval_is_students_t(self):
        diffs = claims.paired_differences(self.groups())
        before = self.find(diffs, "IQF", "before", "reward")
        self.assertEqual(before.seeds, [1, 2, 3])
        self.assertEqual(before.differences, [10, 20, 30])
        self.assertAlmostEqual(before.mean, 20.0)
        self.assertAlmostEqual(before.ci95, 4.3027 * 10 / 3 ** 0.5, places=3)
        self.assertEqual(before.verdict(), "neither at 95% (the interval includes 0)")
        self.assertEqual(self.find(diffs, "IQF", "after", "reward").verdict(), "RQF above IQF at 95%")
        stable_after = self.find(diffs, "IQF", "after", "stable")
        self.assertEqual(stable_after.verdict(), "IQF above RQF at 95%")  # -0.1 in every seed: no spread

    def test_only_seeds_both_groups_tested_are_paired_and_one_seed_gives_no_interval(self):
        diffs = claims.paired_differences(self.groups())
        self.assertEqual(self.find(diffs, "SUM", "before", "reward").seeds, [1, 2])
        after = self.find(diffs, "SUM", "after", "reward")
        self.assertEqual((after.seeds, after.differences), ([1], [10]))
        self.assertEqual(after.verdict(), "one seed: no interval")

    def test_a_comparison_needs_both_groups(self):
        groups = self.groups()
        del groups["SUM"]
        self.assertEqual({d.second for d in claims.paired_differences(groups)}, {"IQF"})
        self.assertEqual(claims.paired_differences({"IQF": groups["IQF"]}), [])

    def test_the_files_give_each_difference_its_row(self):
        with tempfile.TemporaryDirectory() as tmp:
            lines = claims.write_claims(self.groups(), os.path.join(tmp, "c.md"), os.path.join(tmp, "c.csv"))
            with open(os.path.join(tmp, "c.csv"), newline="") as f:
                rows = list(csv.DictReader(f))
            self.assertEqual(sorted(os.listdir(tmp)), ["c.csv", "c.md"])
        self.assertEqual(len(rows), 8)
        row = [r for r in rows if r["comparison"] == "RQF-IQF" and r["phase"] == "after" and r["metric"] == "reward"][0]
        self.assertEqual((row["seeds"], row["differences"]), ("1 2 3", "50 60 70"))
        self.assertAlmostEqual(float(row["mean"]), 60.0)
        self.assertIn("| RQF − IQF | after | reward | 1: +50.0, 2: +60.0, 3: +70.0 | +60.0 ± 24.8 | "
                      "RQF above IQF at 95% |", lines)


class FakeRunDir:
    def __init__(self, run_dir, algorithm, seed):
        self.run_dir, self.algorithm, self.seed = run_dir, algorithm, seed


class RunLabelTest(unittest.TestCase):
    def test_a_grid_name_other_than_the_algorithm_labels_the_run(self):
        self.assertEqual(run_groups.run_label(FakeRunDir("/x/rqf_c0-seed2", "RQF", 2)), "RQF_C0")
        self.assertEqual(run_groups.run_label(FakeRunDir("/x/rqf-seed2", "RQF", 2)), "RQF")
        self.assertEqual(run_groups.run_label(FakeRunDir("/x/my-run", "SUM", 1)), "SUM")
        self.assertEqual(run_groups.run_label(FakeRunDir("/x/rqf-seed2", "RQF", 2), "huber"), "huber")

    def test_groups_are_by_label_in_the_papers_order_then_the_control(self):
        runs = []
        for d, a, s in (("rqf_c0-seed1", "RQF", 1), ("sum-seed1", "SUM", 1), ("rqf-seed1", "RQF", 1),
                        ("iqf-seed1", "IQF", 1)):
            run = FakeRunDir(d, a, s)
            run.label = run_groups.run_label(run)
            runs.append(run)
        self.assertEqual(list(run_groups.group_runs(runs)), ["IQF", "RQF", "SUM", "RQF_C0"])


class RunCompletenessTest(unittest.TestCase):
    """A run is complete when its learner logged the end or, in a folder of its CSVs alone (docs/results/), when
    eval.csv holds the end-of-training final test."""

    def write_run(self, directory, rounds, log=None):
        os.makedirs(directory)
        with open(os.path.join(directory, "run_id"), "w") as f:
            f.write("r\n")
        with open(os.path.join(directory, "config.textproto"), "w") as f:
            f.write("total_training_episodes: 200\nevaluation { final_test_episodes: 10 }\n")
        with open(os.path.join(directory, "eval.csv"), "w", newline="") as f:
            writer = csv.writer(f)
            writer.writerow(run_data.EVAL_COLUMNS)
            for n, (episode, final) in enumerate(rounds, 1):
                writer.writerow([n, episode, n, 10, 1.0, 0.5, 1.0, 1.0, 100, int(final), 0])
        if log is not None:
            with open(os.path.join(directory, "learner.log"), "w") as f:
                f.write(log)

    def test_the_final_test_at_the_end_completes_a_run_of_csvs_alone(self):
        with tempfile.TemporaryDirectory() as tmp:
            self.write_run(os.path.join(tmp, "done"), [(100, False), (200, True)])
            self.write_run(os.path.join(tmp, "stopped"), [(100, False), (150, False)])
            self.write_run(os.path.join(tmp, "logged"), [(100, False), (200, True)], log="learner: stop requested\n")
            self.assertTrue(run_data.RunData(os.path.join(tmp, "done")).complete)
            self.assertFalse(run_data.RunData(os.path.join(tmp, "stopped")).complete)
            # With a log, the log decides.
            self.assertFalse(run_data.RunData(os.path.join(tmp, "logged")).complete)


class LearnerCurvesTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.TemporaryDirectory()
        self.stable = os.path.join(self.tmp.name, "stable.csv")
        self.diverging = os.path.join(self.tmp.name, "diverging.csv")
        write_learner_csv(self.stable, [(100, 60.0, 1.0, 0.25), (200, 40.0, 2.0, 0.25), (300, 30.0, 2.5, 0.025)])
        write_learner_csv(self.diverging, [(100, 60.0, 1.0, 4.0), (200, 2e4, 90.0, 4.0), (300, 1e7, 900.0, 4.0)],
                          per_agent=True)

    def tearDown(self):
        self.tmp.cleanup()

    def test_the_graph_switch_is_the_update_at_which_the_team_weights_change(self):
        self.assertEqual(learner_curves.LearnerCurve("a", self.stable).graph_switches(), [300])
        self.assertEqual(learner_curves.LearnerCurve("b", self.diverging).graph_switches(), [])

    def test_the_maximisation_gap_is_the_mean_over_agents_of_target_max_minus_q(self):
        self.assertEqual(learner_curves.LearnerCurve("b", self.diverging).maximisation_gap(), [1.0, 2.0, 3.0])
        self.assertIsNone(learner_curves.LearnerCurve("a", self.stable).maximisation_gap())

    def test_the_greedy_action_square_is_read_per_agent_where_the_columns_exist(self):
        self.assertEqual(learner_curves.LearnerCurve("b", self.diverging).greedy_square(),
                         {"0": [0.25] * 3, "1": [0.5] * 3})
        self.assertIsNone(learner_curves.LearnerCurve("a", self.stable).greedy_square())

    def test_curves_are_grouped_by_their_label_without_the_seed_one_colour_each(self):
        self.assertEqual(learner_curves.curve_group("RQF-seed12"), "RQF")
        self.assertEqual(learner_curves.curve_group("rqf_c0_seed1"), "rqf_c0")
        self.assertEqual(learner_curves.curve_group("huber"), "huber")
        colours = learner_curves.group_colours(["a", "b", "c"])
        self.assertEqual(len(set(colours.values())), 3)
        many = learner_curves.group_colours([str(k) for k in range(16)])
        self.assertEqual(len(set(map(str, many.values()))), 16, "no colour repeats under 20 groups")

    def test_many_runs_make_one_legend_entry_per_group_below_the_panels_and_plain_ticks(self):
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        curves = [learner_curves.LearnerCurve(f"{g}-seed{k}", self.diverging if g == "B" else self.stable)
                  for g in ("A", "B") for k in (1, 2, 3)]
        png = os.path.join(self.tmp.name, "learner.png")
        captured = {}
        savefig = plt.Figure.savefig

        def capture(fig, *args, **kwargs):
            captured["fig"] = fig
            return savefig(fig, *args, **kwargs)

        plt.Figure.savefig = capture
        try:
            learner_curves.write_learner_curves(curves, png)
        finally:
            plt.Figure.savefig = savefig
        self.assertTrue(os.path.getsize(png) > 0)
        fig = captured["fig"]
        self.assertEqual(len(fig.legends), 1)
        self.assertTrue(all(ax.get_legend() is None for ax in fig.axes), "no legend over a panel")
        entries = [t.get_text() for t in fig.legends[0].get_texts()]
        self.assertEqual(entries[:2], ["A (3 runs)", "B (3 runs)"])
        # One colour per group: the mean-Q panel's six lines in two colours.
        colours = {str(line.get_color()) for line in fig.axes[0].get_lines()}
        self.assertEqual(len(colours), 2)
        for ax in fig.axes:
            for label in ax.get_yticklabels():
                self.assertNotIn("times", label.get_text())
                self.assertNotIn("^", label.get_text())

    def test_divergence_is_the_first_update_whose_loss_passes_the_threshold(self):
        self.assertEqual(learner_curves.LearnerCurve("b", self.diverging).first_update_above("loss", 1e4), 200)
        self.assertIsNone(learner_curves.LearnerCurve("a", self.stable).first_update_above("loss", 1e4))

    def test_the_command_writes_the_figure_and_a_summary_row_per_curve(self):
        png = os.path.join(self.tmp.name, "curves.png")
        summary = os.path.join(self.tmp.name, "curves.csv")
        rc = learner_curves.main(["--csv", f"w=1/16={self.stable}", f"w=1={self.diverging}", "--out", png,
                                  "--csv-out", summary])
        self.assertEqual(rc, 0)
        with open(png, "rb") as f:
            self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n")
        with open(summary, newline="") as f:
            rows = {r["label"]: r for r in csv.DictReader(f)}
        self.assertEqual(rows["w=1/16"]["first_update_loss_above_1e4"], "")
        self.assertEqual(rows["w=1"]["first_update_loss_above_1e4"], "200")
        self.assertEqual(rows["w=1"]["max_mean_q"], "900")
        self.assertEqual(rows["w=1"]["max_maximisation_gap"], "3")
        self.assertEqual(rows["w=1/16"]["max_maximisation_gap"], "")

    def test_a_file_that_is_not_a_learner_csv_is_a_usage_error_naming_it(self):
        other = os.path.join(self.tmp.name, "eval.csv")
        with open(other, "w") as f:
            f.write("round,mean_return\n1,2\n")
        script = os.path.join(os.path.dirname(learner_curves.__file__), "learner_curves.py")
        if not os.path.isfile(script):  # the build folder holds it as rqf-learner-curves
            script = os.path.join(os.path.dirname(learner_curves.__file__), "rqf-learner-curves")
        result = subprocess.run([sys.executable, script, "--csv", f"x={other}", "--out",
                                 os.path.join(self.tmp.name, "x.png")], capture_output=True, text=True, timeout=60)
        self.assertEqual(result.returncode, 2)
        self.assertIn("eval.csv: not a learner.csv: no column updates", result.stderr)
        self.assertEqual(learner_curves.main(["--csv", "no-label-here", "--out", "x.png"]), 2)


if __name__ == "__main__":
    unittest.main(verbosity=2)
