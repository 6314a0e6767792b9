#!/usr/bin/python3
"""The report's parts that need no run: the text-format reader, the Student t interval and its clipped form
for stable fractions, the learner diagnostics, the departures from the paper's settings, the recovery time,
the paired claims and Table I in both readings of the paper's team reward, the number of agents and the
grouping of runs."""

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
import run_notes  # noqa: E402
import seed_statistics  # noqa: E402
import table1  # noqa: E402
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


class ProportionIntervalTest(unittest.TestCase):
    def test_a_stable_fraction_interval_is_the_t_interval_clipped_to_0_1(self):
        low, high = seed_statistics.proportion_interval(0.5, 0.1)
        self.assertAlmostEqual(low, 0.4)
        self.assertAlmostEqual(high, 0.6)
        self.assertEqual(seed_statistics.proportion_interval(0.85, 1.91), (0.0, 1.0))

    def test_it_is_printed_as_the_mean_and_its_bounds_never_as_plus_minus_past_1(self):
        # Two seeds, 0.70 and 1.00: mean 0.85, t interval 12.706 * 0.212 / sqrt(2) = 1.91, i.e. [-1.06, 2.76].
        mean, ci, _ = seed_statistics.mean_ci95([0.70, 1.00])
        self.assertAlmostEqual(ci, 1.906, places=3)
        self.assertEqual(seed_statistics.format_proportion(mean, ci), "0.85 [0.00, 1.00]")
        self.assertEqual(seed_statistics.format_proportion(0.85, None), "0.85 (1 seed, no CI)")
        self.assertEqual(seed_statistics.format_proportion(None, None), "no data")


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
    # Three rounds after the malfunction whose mean is the level: recovered at the third, 300 episodes after it.
    REGAINED = [(1100, 100.0), (1200, 100.0), (1300, 100.0)]

    def write(self, groups):
        """recovery.md's lines and recovery.csv's rows for {label: runs}."""
        with tempfile.TemporaryDirectory() as tmp:
            lines = recovery.write_recovery(groups, os.path.join(tmp, "r.md"), os.path.join(tmp, "r.csv"))
            with open(os.path.join(tmp, "r.csv")) as f:
                return lines, list(csv.DictReader(f))

    def test_recovery_is_the_first_round_whose_three_round_mean_regains_80_percent(self):
        run = FakeEvalRun(1, 1000, self.BEFORE + [(1100, 10.0), (1200, 60.0), (1300, 90.0), (1400, 95.0),
                                                  (1500, 100.0)])
        rec = recovery.recovery(run)
        self.assertAlmostEqual(rec.level, 100.0)
        self.assertAlmostEqual(rec.threshold, 80.0)
        # Full windows: [10, 60, 90] 53.3 at episode 1300, [60, 90, 95] 81.7 >= 80 at episode 1400.
        self.assertEqual(rec.episodes, 400)

    def test_one_lucky_round_after_the_malfunction_is_not_a_recovery(self):
        # The first round is at the level, the next two far below it: a window of the first round alone (the old
        # rule) would say "recovered at 100"; the full windows [100, 0, 0] 33.3 and [0, 0, 60] 20 do not reach 80.
        run = FakeEvalRun(1, 1000, self.BEFORE + [(1100, 100.0), (1200, 0.0), (1300, 0.0), (1400, 60.0)])
        rec = recovery.recovery(run)
        self.assertIsNone(rec.episodes)
        self.assertEqual(rec.status(), "not recovered")

    def test_the_earliest_recovery_is_at_the_third_round_after_the_malfunction(self):
        rec = recovery.recovery(FakeEvalRun(1, 1000, self.BEFORE + self.REGAINED))
        self.assertEqual((rec.episodes, rec.round), (300, 13))

    def test_fewer_than_three_rounds_after_the_malfunction_are_no_data_not_a_failure_to_recover(self):
        rec = recovery.recovery(FakeEvalRun(1, 1000, self.BEFORE + [(1100, 100.0), (1200, 100.0)]))
        self.assertIsNone(rec.episodes)
        self.assertFalse(rec.measured)
        self.assertEqual(rec.status(), "fewer than 3 rounds after the malfunction")
        lines, _ = self.write({"RQF": [FakeEvalRun(1, 1000, self.BEFORE + [(1100, 100.0)])]})
        self.assertIn("| RQF | no data | 0 of 0 | seed 1: fewer than 3 rounds after the malfunction |", lines)

    def test_a_negative_level_must_be_regained_within_20_percent_of_its_size(self):
        run = FakeEvalRun(1, 1000, [(900, -50.0), (1100, -61.0), (1200, -59.0), (1300, -61.0), (1400, -59.0)])
        rec = recovery.recovery(run)
        self.assertAlmostEqual(rec.threshold, -60.0)
        self.assertTrue(rec.negative_level)
        # Full windows: [-61, -59, -61] -60.3 < -60 at episode 1300, [-59, -61, -59] -59.7 >= -60 at episode 1400.
        self.assertEqual(rec.episodes, 400)

    def test_the_seeds_with_a_negative_level_are_named_and_the_rule_for_them_is_stated(self):
        negative = FakeEvalRun(2, 1000, [(900, -50.0), (1100, -50.0), (1200, -50.0), (1300, -50.0)])
        lines, rows = self.write({"IQF": [FakeEvalRun(1, 1000, self.BEFORE + self.REGAINED), negative]})
        self.assertIn("| IQF | 300 [300, 300] | 2 of 2 | seed 1: 300, seed 2: 300 (negative level -50.0: threshold "
                      "-60.0) |", lines)
        self.assertIn("For a negative level that threshold is 20% worse than the level", lines[-1])
        self.assertIn("negative levels: IQF seed 2 (level -50.0, threshold -60.0)", lines[-1])
        self.assertEqual([r["negative_level"] for r in rows], ["0", "1"])

    def test_a_run_that_never_regains_it_is_not_recovered_and_one_without_malfunction_has_no_data(self):
        never = FakeEvalRun(1, 1000, self.BEFORE + [(1100, 10.0), (1200, 10.0), (1300, 10.0)])
        self.assertEqual(recovery.recovery(never).status(), "not recovered")
        self.assertIsNone(recovery.recovery(FakeEvalRun(1, None, self.BEFORE)))

    def test_the_papers_schedule_takes_its_level_from_the_500_episodes_before_episode_30000(self):
        # 60,000 episodes, a round every 100, the malfunction at 30,000: 150 up to episode 29,400, 200 over the
        # level's window [29,500, 30,000), 100 for 2,000 episodes after it, then 200 again.
        returns = [(e, 150.0 if e < 29500 else 200.0 if e < 30000 else 100.0 if e <= 32000 else 200.0)
                   for e in range(100, 60001, 100)]
        rec = recovery.recovery(FakeEvalRun(1, 30000, returns))
        self.assertAlmostEqual(rec.level, 200.0)
        self.assertEqual(rec.rounds_after, 300)
        # Threshold 160: the first window with two rounds of 200 again, episodes 32,000-32,200, has mean 166.7.
        self.assertEqual(rec.episodes, 2200)

    def test_the_table_gives_the_mean_over_recovered_seeds_and_counts_them(self):
        runs = [FakeEvalRun(1, 1000, self.BEFORE + self.REGAINED),
                FakeEvalRun(2, 1000, self.BEFORE + [(1100, 0.0), (1200, 0.0), (1300, 0.0)])]
        lines, rows = self.write({"RQF": runs})
        self.assertIn("| RQF | 300 (1 seed, no CI) | 1 of 2 | seed 1: 300, seed 2: not recovered |", lines)
        self.assertEqual([r["status"] for r in rows], ["recovered", "not recovered"])

    def test_the_interval_of_a_recovery_time_is_clipped_at_zero(self):
        # Recoveries of 300, 900 and 300 episodes: mean 500, t interval +- 4.303 * 346.4 / sqrt(3) = 860.5, which
        # would reach -360.
        # Seed 2: eight rounds of 0, then 240 at episode 1900, whose window [0, 0, 240] is the first to reach 80.
        after = {1: self.REGAINED, 2: [(e, 0.0) for e in range(1100, 1900, 100)] + [(1900, 240.0)], 3: self.REGAINED}
        runs = [FakeEvalRun(seed, 1000, self.BEFORE + after[seed]) for seed in (1, 2, 3)]
        lines, _ = self.write({"IQF": runs})
        self.assertIn("| IQF | 500 [0, 1361] | 3 of 3 | seed 1: 300, seed 2: 900, seed 3: 300 |", lines)
        self.assertEqual(recovery.recovery_cell(300.0, 50.0), "300 [250, 350]")


class FakeFinalTest:
    def __init__(self, mean_return, stable_fraction, episodes=1000):
        self.mean_return, self.stable_fraction, self.episodes = mean_return, stable_fraction, episodes


class FakeTestedRun:
    """A run with final tests {phase: (mean_return, stable_fraction)}; a phase left out has none."""

    def __init__(self, seed, tests, agents=4):
        self.seed, self.agents = seed, agents
        self.agents_source = "learner.csv's c_j columns"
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

    def find(self, diffs, second, phase, metric, reading="a"):
        [d] = [d for d in diffs if d.second == second and d.phase == phase and d.metric == metric
               and d.reading == (reading if metric == "reward" else None)]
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
        self.assertEqual(len(rows), 12, "2 comparisons x 2 phases x (reward in 2 readings, stable)")
        row = [r for r in rows if r["comparison"] == "RQF-IQF" and r["phase"] == "after" and r["metric"] == "reward"
               and r["reading"] == "a"][0]
        self.assertEqual((row["seeds"], row["differences"]), ("1 2 3", "50 60 70"))
        self.assertAlmostEqual(float(row["mean"]), 60.0)
        self.assertIn("| RQF − IQF | after | reward, reading (a): the team scalar per episode | 1: +50.0, 2: +60.0, "
                      "3: +70.0 | +60.0 ± 24.8 | RQF above IQF at 95% | +351.9 | no |", lines)
        self.assertIn("| RQF − IQF | after | reward, reading (b): summed over the 4 agents (×4) | 1: +200.0, "
                      "2: +240.0, 3: +280.0 | +240.0 ± 99.4 | RQF above IQF at 95% | +351.9 | no |", lines)

    def test_reading_b_is_each_runs_return_times_its_agents_so_four_times_reading_a_interval_included(self):
        diffs = claims.paired_differences(self.groups())
        a, b = self.find(diffs, "IQF", "before", "reward", "a"), self.find(diffs, "IQF", "before", "reward", "b")
        self.assertEqual(b.differences, [4 * x for x in a.differences])
        self.assertAlmostEqual(b.mean, 4 * a.mean)
        self.assertAlmostEqual(b.ci95, 4 * a.ci95)
        self.assertEqual(b.verdict(), a.verdict())
        # The stable fraction is one row, the same in both readings.
        self.assertEqual(len([d for d in diffs if d.second == "IQF" and d.phase == "before" and d.metric == "stable"]),
                         1)

    def test_reading_b_scales_each_run_by_its_own_number_of_agents(self):
        groups = {"RQF": [FakeTestedRun(1, {0: (10, 0.5)}, agents=2)], "IQF": [FakeTestedRun(1, {0: (3, 0.5)})]}
        b = self.find(claims.paired_differences(groups), "IQF", "before", "reward", "b")
        self.assertEqual(b.differences, [2 * 10 - 4 * 3])

    def test_the_papers_difference_of_its_means_stands_beside_ours_with_whether_our_interval_holds_it(self):
        diffs = claims.paired_differences(self.groups())
        before = self.find(diffs, "IQF", "before", "reward", "b")  # +80 +- 99.4: [-19.4, 179.4]
        self.assertAlmostEqual(before.paper(), 663.74 - 566.43)
        self.assertEqual(before.paper_inside(), "yes")
        self.assertEqual(self.find(diffs, "IQF", "before", "reward", "a").paper_inside(), "no")  # [-4.8, 44.8]
        self.assertIsNone(self.find(diffs, "SUM", "before", "reward").paper(), "the paper has no SUM")
        self.assertEqual(self.find(diffs, "SUM", "after", "reward").paper_inside(), "")


class Table1Test(unittest.TestCase):
    def groups(self):
        # IQF before: 140.0, 141.6, 143.2 (mean 141.6, t interval 4.303 * 1.6 / sqrt(3) = 3.97), x4: 566.4 +- 15.9,
        # inside the paper's 566.43 +- 15.64; after: 190, 200, 210 (200 +- 24.8), inside the paper's
        # 380.76 +- 217.52, x4: 800, not. Stable before 0.9, 1.0, 1.0: 0.967 +- 0.143, whose t interval passes 1.
        return {"IQF": [FakeTestedRun(s, {0: b, 1: a}) for s, b, a in
                        ((1, (140.0, 0.9), (190.0, 0.80)), (2, (141.6, 1.0), (200.0, 0.90)),
                         (3, (143.2, 1.0), (210.0, 0.85)))],
                "SUM": [FakeTestedRun(1, {0: (10.0, 0.5), 1: (20.0, 0.5)})]}

    def rows(self):
        return {row[0]: row[1:] for row in table1.table1_rows(table1.table1_cells(self.groups()),
                                                              {"IQF": 4, "SUM": 4})}

    def test_our_team_reward_is_given_in_both_readings_beside_the_papers_numbers(self):
        rows = self.rows()
        self.assertEqual(list(rows)[:4], ["IQF (ours, 3 seeds), reading (a): the team scalar per episode",
                                          "IQF (ours, 3 seeds), reading (b): summed over the 4 agents (×4)",
                                          "IQF (paper, 3 runs)",
                                          "IQF: which reading puts ours inside the paper's 95% interval"])
        self.assertEqual(rows["IQF (ours, 3 seeds), reading (a): the team scalar per episode"][0::2],
                         ["141.60 ± 3.97", "200.00 ± 24.84"])
        self.assertEqual(rows["IQF (ours, 3 seeds), reading (b): summed over the 4 agents (×4)"][0::2],
                         ["566.40 ± 15.90", "800.00 ± 99.37"])
        self.assertEqual(rows["IQF (paper, 3 runs)"], ["566.43 ± 15.64", "0.98 ± 0.00", "380.76 ± 217.52",
                                                       "0.87 ± 0.08"])

    def test_the_last_row_says_which_reading_puts_ours_inside_the_papers_interval(self):
        self.assertEqual(self.rows()["IQF: which reading puts ours inside the paper's 95% interval"],
                         ["reading (b) only", "no (the same in both)", "reading (a) only", "yes (the same in both)"])

    def test_a_group_the_paper_lacks_has_our_rows_only(self):
        self.assertEqual([label for label in self.rows() if label.startswith("SUM")],
                         ["SUM (ours, 1 seed), reading (a): the team scalar per episode",
                          "SUM (ours, 1 seed), reading (b): summed over the 4 agents (×4)"])

    def test_the_stable_fraction_is_the_same_in_both_readings_with_its_interval_clipped_at_1(self):
        rows = self.rows()
        for reading in ("reading (a): the team scalar per episode", "reading (b): summed over the 4 agents (×4)"):
            self.assertEqual(rows[f"IQF (ours, 3 seeds), {reading}"][1], "0.97 [0.82, 1.00]")

    def test_the_files_hold_both_readings_the_papers_numbers_and_the_number_of_agents(self):
        with tempfile.TemporaryDirectory() as tmp:
            paths = [os.path.join(tmp, name) for name in ("t.md", "t.csv", "t.png")]
            table1.write_table1(self.groups(), *paths, notes=[])
            with open(paths[0]) as f:
                markdown = f.read()
            with open(paths[1], newline="") as f:
                rows = {(r["algorithm"], r["phase"], r["metric"], r["reading"]): r for r in csv.DictReader(f)}
        a, b = rows[("IQF", "before", "reward", "a")], rows[("IQF", "before", "reward", "b")]
        self.assertAlmostEqual(float(b["mean"]), 4 * float(a["mean"]))
        self.assertAlmostEqual(float(b["ci95"]), 4 * float(a["ci95"]))
        self.assertEqual((b["agents"], b["paper_mean"], b["paper_ci95"], b["inside_paper_ci95"]),
                         ("4", "566.43", "15.64", "yes"))
        self.assertEqual(a["inside_paper_ci95"], "no")
        stable = rows[("IQF", "before", "stable", "a and b")]
        self.assertEqual(float(stable["high"]), 1.0)
        self.assertGreater(float(stable["mean"]) + float(stable["ci95"]), 1.0, "the t interval itself passes 1")
        self.assertIn("**reading (a): the team scalar per episode**", markdown)
        self.assertIn("**reading (b): summed over the agents as well**", markdown)
        self.assertIn("a flip counts -100 per agent, -400 with four", markdown)
        self.assertIn("Reading (b)'s number of agents, per group: IQF 4 (learner.csv's c_j columns)", markdown)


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


def write_run_dir(directory, rounds, log=None, learner_header=None):
    """A run directory of a 200-episode config: eval.csv rounds [(episode, final_test)], an optional learner.log
    and an optional learner.csv holding only its header."""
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
    if learner_header is not None:
        with open(os.path.join(directory, "learner.csv"), "w") as f:
            f.write(",".join(learner_header) + "\n")


class RunCompletenessTest(unittest.TestCase):
    """A run is complete when its learner logged the end or, in a folder of its CSVs alone (docs/results/), when
    eval.csv holds the end-of-training final test."""

    def test_the_final_test_at_the_end_completes_a_run_of_csvs_alone(self):
        with tempfile.TemporaryDirectory() as tmp:
            write_run_dir(os.path.join(tmp, "done"), [(100, False), (200, True)])
            write_run_dir(os.path.join(tmp, "stopped"), [(100, False), (150, False)])
            write_run_dir(os.path.join(tmp, "logged"), [(100, False), (200, True)], log="learner: stop requested\n")
            self.assertTrue(run_data.RunData(os.path.join(tmp, "done")).complete)
            self.assertFalse(run_data.RunData(os.path.join(tmp, "stopped")).complete)
            # With a log, the log decides.
            self.assertFalse(run_data.RunData(os.path.join(tmp, "logged")).complete)


class MissingRoundsTest(unittest.TestCase):
    """Issue 30: rounds that fell due and have no eval.csv row are counted per run, with eval_missed.csv's reasons."""

    def test_every_due_round_without_a_row_is_counted_and_those_listed_by_the_learner_say_so(self):
        with tempfile.TemporaryDirectory() as tmp:
            # every_episodes 100 (the default), 500 episodes: rounds due at 100..400, the end's is the final test.
            run = os.path.join(tmp, "gaps")
            write_run_dir(run, [(100, False), (400, False), (500, True)])
            with open(os.path.join(run, "config.textproto"), "w") as f:
                f.write("total_training_episodes: 500\nevaluation { final_test_episodes: 10 }\n")
            with open(os.path.join(run, "eval_missed.csv"), "w") as f:
                f.write("global_episode,version,reason\n200,7,the round due at episode 300 fell due first\n")
            data = run_data.RunData(run)
            self.assertTrue(data.complete)
            self.assertEqual(data.missing_periodic_rounds(), [200, 300])
            self.assertEqual(data.missed, {200: "the round due at episode 300 fell due first"})
            notes = run_notes.missing_data_notes({"RQF": [data]})
            self.assertIn("RQF-seed0: 2 periodic evaluation round(s) missing from eval.csv (due at episodes 200, 300); "
                          "1 listed with the reason in eval_missed.csv", notes)

    def test_a_run_still_going_counts_only_up_to_its_last_round(self):
        with tempfile.TemporaryDirectory() as tmp:
            write_run_dir(os.path.join(tmp, "live"), [(100, False), (300, False)])
            self.assertEqual(run_data.RunData(os.path.join(tmp, "live")).missing_periodic_rounds(), [200])
            write_run_dir(os.path.join(tmp, "whole"), [(100, False), (200, True)])
            self.assertEqual(run_data.RunData(os.path.join(tmp, "whole")).missing_periodic_rounds(), [])


class RunAgentsTest(unittest.TestCase):
    """Reading (b)'s factor: the number of agents, from learner.csv's team weights c_j, else the Ant 4x2's 4."""

    def test_the_agents_are_counted_from_learner_csvs_team_weight_columns(self):
        with tempfile.TemporaryDirectory() as tmp:
            write_run_dir(os.path.join(tmp, "four"), [(100, False)],
                          learner_header=["updates", "loss", "c_0", "c_1", "c_2", "c_3", "q_0", "q_1", "q_2", "q_3"])
            write_run_dir(os.path.join(tmp, "two"), [(100, False)], learner_header=["updates", "c_0", "c_1", "c_10x"])
            four, two = run_data.RunData(os.path.join(tmp, "four")), run_data.RunData(os.path.join(tmp, "two"))
        self.assertEqual((four.agents, four.agents_source), (4, "learner.csv's c_j columns"))
        self.assertEqual(two.agents, 2)

    def test_a_run_without_learner_csv_has_the_ant_4x2s_four_agents_and_says_it_is_the_default(self):
        with tempfile.TemporaryDirectory() as tmp:
            write_run_dir(os.path.join(tmp, "bare"), [(100, False)])
            run = run_data.RunData(os.path.join(tmp, "bare"))
        self.assertEqual(run.agents, 4)
        self.assertIn("by default", run.agents_source)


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
