#!/usr/bin/python3
"""The report's parts that need no run: the text-format reader and the Student t interval."""

import os
import sys
import unittest

sys.path.insert(0, os.environ.get("RQF_REPORT_DIR", os.path.join(os.path.dirname(__file__), "..", "..", "..",
                                                                 "tools", "report")))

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


if __name__ == "__main__":
    unittest.main(verbosity=2)
