"""The paper's claims as paired differences over seeds.

Runs of two groups with the same seed met the same environments (the seed sets the env noise and the
initial weights alike), so a claim "A above B" is read off the per-seed differences A - B of the final tests
(eval.csv rows with final_test = 1; phase 0 before the malfunction, 1 after it): their mean with a 95% Student
t interval over the seeds both groups have (n - 1 degrees of freedom). A claim is shown at 95% when the
interval excludes 0 on its side; an interval across 0 shows neither direction, and one seed gives none.

The comparisons, where both groups are there: RQF against IQF (the paper's claims that RQF does at least as
well as IQF before the malfunction and better after it) and RQF against SUM (the relational graph against the
plain sum with the same learner, the control for what the graph adds). The paper's third claim, that RQF
regains its reward after the malfunction, is recovery.md's."""

import csv
import os

from seed_statistics import mean_ci95

COMPARISONS = (("RQF", "IQF"), ("RQF", "SUM"))
PHASES = (("before", 0), ("after", 1))
METRICS = (("reward", "mean_return"), ("stable", "stable_fraction"))


class PairedDifference:
    __slots__ = ("first", "second", "phase", "metric", "seeds", "differences", "mean", "ci95")

    def __init__(self, first, second, phase, metric, seeds, differences):
        self.first, self.second, self.phase, self.metric = first, second, phase, metric
        self.seeds, self.differences = seeds, differences
        self.mean, self.ci95, _ = mean_ci95(differences)

    def verdict(self):
        """What the interval shows, in words."""
        if not self.differences:
            return "no seed in common"
        if self.ci95 is None:
            return "one seed: no interval"
        if self.mean - self.ci95 > 0:
            return f"{self.first} above {self.second} at 95%"
        if self.mean + self.ci95 < 0:
            return f"{self.second} above {self.first} at 95%"
        return "neither at 95% (the interval includes 0)"


def paired_difference(groups, first, second, phase_name, phase, metric, column):
    """The per-seed differences first - second of one final-test metric, over the seeds both have tests for."""
    def by_seed(algorithm):
        tests = {}
        for run in groups[algorithm]:
            test = run.final_test(phase)
            if test is not None:
                tests[run.seed] = getattr(test, column)
        return tests

    a, b = by_seed(first), by_seed(second)
    seeds = sorted(set(a) & set(b))
    return PairedDifference(first, second, phase_name, metric, seeds, [a[s] - b[s] for s in seeds])


def paired_differences(groups):
    """Every comparison of COMPARISONS whose two groups are both present, per phase and metric."""
    return [paired_difference(groups, first, second, phase_name, phase, metric, column)
            for first, second in COMPARISONS if first in groups and second in groups
            for phase_name, phase in PHASES for metric, column in METRICS]


def format_signed(value, digits):
    return f"{value:+.{digits}f}"


def write_claims(groups, md_path, csv_path):
    """claims.md and claims.csv; returns the Markdown table's lines."""
    diffs = paired_differences(groups)
    with open(csv_path + ".tmp", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["comparison", "phase", "metric", "n_seeds", "seeds", "differences", "mean", "ci95", "verdict"])
        for d in diffs:
            w.writerow([f"{d.first}-{d.second}", d.phase, d.metric, len(d.seeds), " ".join(map(str, d.seeds)),
                        " ".join(repr(x) for x in d.differences), "" if d.mean is None else repr(d.mean),
                        "" if d.ci95 is None else repr(d.ci95), d.verdict()])
    os.replace(csv_path + ".tmp", csv_path)
    lines = ["| comparison | phase | metric | per seed (seed: difference) | mean ± 95% CI | shown |",
             "|---|---|---|---|---|---|"]
    for d in diffs:
        digits = 1 if d.metric == "reward" else 3
        per_seed = ", ".join(f"{s}: {format_signed(x, digits)}" for s, x in zip(d.seeds, d.differences)) or "–"
        if d.mean is None:
            cell = "no data"
        elif d.ci95 is None:
            cell = f"{format_signed(d.mean, digits)} (1 seed)"
        else:
            cell = f"{format_signed(d.mean, digits)} ± {d.ci95:.{digits}f}"
        lines.append(f"| {d.first} − {d.second} | {d.phase} | {d.metric} | {per_seed} | {cell} | {d.verdict()} |")
    text = ["# The paper's claims as paired differences over seeds", "",
            "Final tests (before / after the malfunction) of two groups with the same seed, differenced seed by "
            "seed; mean ± 95% Student t interval over the seeds both groups have (n - 1 degrees of freedom). "
            "Reward: the greedy team return; stable: the fraction of test episodes never upside down. The "
            "recovery claim is in recovery.md.", ""] + lines
    if not diffs:
        text.append("\nNo comparison: the runs hold no two of the groups RQF, IQF, SUM.")
    with open(md_path + ".tmp", "w", encoding="utf-8") as f:
        f.write("\n".join(text) + "\n")
    os.replace(md_path + ".tmp", md_path)
    return lines
