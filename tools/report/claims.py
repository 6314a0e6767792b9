"""The paper's claims as paired differences over seeds.

Runs of two groups with the same seed met the same environments (the seed sets the env noise and the
initial weights alike), so a claim "A above B" is read off the per-seed differences A - B of the final tests
(eval.csv rows with final_test = 1; phase 0 before the malfunction, 1 after it): their mean with a 95% Student
t interval over the seeds both groups have (n - 1 degrees of freedom). A claim is shown at 95% when the
interval excludes 0 on its side; an interval across 0 shows neither direction, and one seed gives none.

The comparisons, where both groups are there: RQF against IQF (the paper's claims that RQF does at least as
well as IQF before the malfunction and better after it) and RQF against SUM (the relational graph against the
plain sum with the same learner, the control for what the graph adds). The paper's third claim, that RQF
regains its reward after the malfunction, is recovery.md's.

The reward difference is given in both readings of the paper's team reward (readings.py): (a) the team scalar
per episode, (b) summed over the agents as well (with four agents in both groups, 4 x (a)). Beside it, the
paper's own difference of Table I's means (the paper gives no interval for it: its runs are not paired), and
whether that difference lies inside our 95% interval."""

import csv
import os

from paper_table import PAPER_TABLE1
from readings import READINGS, group_agents, reading_label, team_return
from seed_statistics import mean_ci95

COMPARISONS = (("RQF", "IQF"), ("RQF", "SUM"))
PHASES = (("before", 0), ("after", 1))
# (metric, eval.csv column, reading): the reward in each reading, the stable fraction once (the same in both).
METRICS = tuple(("reward", "mean_return", r) for r in READINGS) + (("stable", "stable_fraction", None),)


class PairedDifference:
    __slots__ = ("first", "second", "phase", "metric", "reading", "seeds", "differences", "mean", "ci95")

    def __init__(self, first, second, phase, metric, seeds, differences, reading=None):
        self.first, self.second, self.phase, self.metric, self.reading = first, second, phase, metric, reading
        self.seeds, self.differences = seeds, differences
        self.mean, self.ci95, _ = mean_ci95(differences)

    def paper(self):
        """The paper's difference of Table I's means in this phase and metric, or None (a group it lacks)."""
        a, b = PAPER_TABLE1.get(self.first), PAPER_TABLE1.get(self.second)
        if a is None or b is None:
            return None
        return a[self.phase][self.metric][0] - b[self.phase][self.metric][0]

    def paper_inside(self):
        """'yes' / 'no' whether the paper's difference lies in our 95% interval; '' with no interval or paper."""
        paper = self.paper()
        if paper is None or self.ci95 is None:
            return ""
        return "yes" if self.mean - self.ci95 <= paper <= self.mean + self.ci95 else "no"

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


def paired_difference(groups, first, second, phase_name, phase, metric, column, reading=None):
    """The per-seed differences first - second of one final-test metric, over the seeds both have tests for;
    a reward in the given reading (each run's return scaled by its own number of agents in reading (b))."""
    def by_seed(algorithm):
        tests = {}
        for run in groups[algorithm]:
            test = run.final_test(phase)
            if test is not None:
                value = getattr(test, column)
                tests[run.seed] = team_return(run, value, reading) if reading else value
        return tests

    a, b = by_seed(first), by_seed(second)
    seeds = sorted(set(a) & set(b))
    return PairedDifference(first, second, phase_name, metric, seeds, [a[s] - b[s] for s in seeds], reading)


def paired_differences(groups):
    """Every comparison of COMPARISONS whose two groups are both present, per phase and metric (the reward in
    each reading)."""
    return [paired_difference(groups, first, second, phase_name, phase, metric, column, reading)
            for first, second in COMPARISONS if first in groups and second in groups
            for phase_name, phase in PHASES for metric, column, reading in METRICS]


def metric_label(d, agents):
    """'reward, reading (a): the team scalar per episode', ..., 'stable'."""
    return d.metric if d.reading is None else f"{d.metric}, {reading_label(d.reading, agents)}"


def format_signed(value, digits):
    return f"{value:+.{digits}f}"


def write_claims(groups, md_path, csv_path):
    """claims.md and claims.csv; returns the Markdown table's lines."""
    diffs = paired_differences(groups)
    agents = group_agents([run for runs in groups.values() for run in runs])
    with open(csv_path + ".tmp", "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["comparison", "phase", "metric", "reading", "n_seeds", "seeds", "differences", "mean", "ci95",
                    "verdict", "paper_difference", "paper_inside_ci95"])
        for d in diffs:
            paper = d.paper()
            w.writerow([f"{d.first}-{d.second}", d.phase, d.metric, d.reading or "a and b", len(d.seeds),
                        " ".join(map(str, d.seeds)), " ".join(repr(x) for x in d.differences),
                        "" if d.mean is None else repr(d.mean), "" if d.ci95 is None else repr(d.ci95), d.verdict(),
                        "" if paper is None else repr(round(paper, 6)), d.paper_inside()])
    os.replace(csv_path + ".tmp", csv_path)
    lines = ["| comparison | phase | metric | per seed (seed: difference) | mean ± 95% CI | shown | "
             "the paper (difference of Table I's means) | the paper's inside our CI |",
             "|---|---|---|---|---|---|---|---|"]
    for d in diffs:
        digits = 1 if d.metric == "reward" else 3
        per_seed = ", ".join(f"{s}: {format_signed(x, digits)}" for s, x in zip(d.seeds, d.differences)) or "–"
        if d.mean is None:
            cell = "no data"
        elif d.ci95 is None:
            cell = f"{format_signed(d.mean, digits)} (1 seed)"
        else:
            cell = f"{format_signed(d.mean, digits)} ± {d.ci95:.{digits}f}"
        paper = d.paper()
        paper_cell = "–" if paper is None else format_signed(paper, digits)
        lines.append(f"| {d.first} − {d.second} | {d.phase} | {metric_label(d, agents)} | {per_seed} | {cell} | "
                     f"{d.verdict()} | {paper_cell} | {d.paper_inside() or '–'} |")
    text = ["# The paper's claims as paired differences over seeds", "",
            "Final tests (before / after the malfunction) of two groups with the same seed, differenced seed by "
            "seed; mean ± 95% Student t interval over the seeds both groups have (n - 1 degrees of freedom). "
            "Reward: the greedy team return, in two readings of the paper's team reward, neither of them proven "
            "(tools/report/readings.py): reading (a), the team scalar per episode (eval.csv's mean_return); "
            "reading (b), the same summed over the agents as well (each run's return times its number of agents, "
            "so with four agents in both groups 4 × (a), interval included). Stable: the fraction of test "
            "episodes never upside down, the same in both readings. Beside ours, the paper's difference of its "
            "Table I means (no interval: its runs are not paired) and whether it lies inside our interval. The "
            "recovery claim is in recovery.md.", ""] + lines
    if not diffs:
        text.append("\nNo comparison: the runs hold no two of the groups RQF, IQF, SUM.")
    with open(md_path + ".tmp", "w", encoding="utf-8") as f:
        f.write("\n".join(text) + "\n")
    os.replace(md_path + ".tmp", md_path)
    return lines
