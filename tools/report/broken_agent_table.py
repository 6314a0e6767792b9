#!/usr/bin/python3
"""rqf-broken-agent-table: does a run come through its malfunction? One row per run, from its CSVs.

  rqf-broken-agent-table --run LABEL=RUN_DIR [LABEL=RUN_DIR ...] --out FILE.md [--csv-out FILE.csv]

The broken agent k is the schedule's first malfunction's agent (config.textproto). The switch is the first
learner.csv row whose team weights c_j differ from the first row's (the learner's graph change at the
malfunction; with no graph change, the first row whose applied_k is above 0). Per run:
  - updates: the last learner.csv row's; switch: the update of the switch row;
  - max loss before / after: the largest finite loss of the rows before / from the switch, and their ratio
    (a run that diverges after the malfunction has a ratio far above 1; the issue's bound is 5);
  - gap after: the range of target_max_k - q_k over the rows from the switch (the broken agent's bootstrap
    target against its value; a max over actions that do nothing drives it above 0 for good);
  - q_k at the switch and at the end;
  - final test before / after: the last final-test round of phase 0 / 1 (mean return +- its 95% CI, stable
    fraction; eval.csv);
  - rounds after: the periodic greedy rounds after the malfunction episode, their count, mean return and mean
    stable fraction.
Values a run does not have yet (no switch, no final test) are "-".

Exit codes: 0 written; 2 bad input (a missing run directory or CSV, a bad LABEL=DIR); 1 anything else.
"""

import argparse
import csv
import math
import os
import sys

from learner_curves import LearnerCsvError, parse_labelled
from run_data import RunData, RunDirError, read_csv_rows, scheduled_malfunctions


def broken_agent(config):
    """The agent of the schedule's first active malfunction, or None."""
    malfunctions = scheduled_malfunctions(config)
    return int(malfunctions[0][1].first("agent", 0)) if malfunctions else None


def number(text):
    try:
        return float(text)
    except (TypeError, ValueError):
        return math.nan


class BrokenAgentRow:
    def __init__(self, label, run_dir):
        self.label = label
        self.run = RunData(run_dir)
        self.algorithm = self.run.algorithm
        self.seed = self.run.seed
        self.agent = broken_agent(self.run.config)
        rows = read_csv_rows(run_dir, "learner.csv")
        if not rows:
            raise RunDirError(f"{run_dir}: learner.csv has no rows")
        self.updates = int(number(rows[-1]["updates"]))
        self.switch_index = self._switch(rows)
        self.switch = None if self.switch_index is None else int(number(rows[self.switch_index]["updates"]))
        losses = [number(r["loss"]) for r in rows]
        split = len(rows) if self.switch_index is None else self.switch_index
        before = [v for v in losses[:split] if math.isfinite(v)]
        after = [v for v in losses[split:] if math.isfinite(v)]
        self.max_loss_before = max(before) if before else math.nan
        self.max_loss_after = max(after) if after else math.nan
        self.loss_ratio = (self.max_loss_after / self.max_loss_before
                           if after and before and self.max_loss_before > 0 else math.nan)
        self.gap_min = self.gap_max = self.q_at_switch = self.q_at_end = math.nan
        if self.agent is not None and self.switch_index is not None:
            k = self.agent
            gaps = [number(r[f"target_max_{k}"]) - number(r[f"q_{k}"]) for r in rows[self.switch_index:]]
            gaps = [g for g in gaps if math.isfinite(g)]
            if gaps:
                self.gap_min, self.gap_max = min(gaps), max(gaps)
            self.q_at_switch = number(rows[self.switch_index][f"q_{k}"])
            self.q_at_end = number(rows[-1][f"q_{k}"])
        self.final_before = self.run.final_test(0)
        self.final_after = self.run.final_test(1)
        malfunction = self.run.malfunctions[0] if self.run.malfunctions else None
        after_rounds = [r for r in self.run.periodic_rounds()
                        if malfunction is not None and r.global_episode > malfunction]
        self.rounds_after = len(after_rounds)
        self.return_after = (sum(r.mean_return for r in after_rounds) / len(after_rounds)
                             if after_rounds else math.nan)
        self.stable_after = (sum(r.stable_fraction for r in after_rounds) / len(after_rounds)
                             if after_rounds else math.nan)
        self.last_episode = max((r.global_episode for r in self.run.rounds), default=0)

    def _switch(self, rows):
        weights = [c for c in rows[0] if c.startswith("c_")]
        first = [rows[0][c] for c in weights]
        for i, r in enumerate(rows):
            if [r[c] for c in weights] != first:
                return i
        if self.agent is not None and f"applied_{self.agent}" in rows[0]:
            for i, r in enumerate(rows):
                if number(r[f"applied_{self.agent}"]) > 0:
                    return i
        return None


def fmt(value, digits=1):
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    if isinstance(value, int):
        return f"{value:,}"
    return f"{value:,.{digits}f}"


def fmt_test(round_):
    if round_ is None:
        return "-"
    return f"{round_.mean_return:+.1f} ± {round_.ci95:.1f}, stable {round_.stable_fraction:.2f}"


COLUMNS = ("label", "algorithm", "seed", "last eval episode", "updates", "switch", "broken agent",
           "max loss before", "max loss after", "after / before", "gap after (min, max)", "q_k at switch",
           "q_k at end", "final test before", "final test after", "rounds after", "return after",
           "stable after")


def markdown(rows):
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + "---|" * len(COLUMNS)]
    for r in rows:
        cells = [r.label, r.algorithm, str(r.seed), fmt(r.last_episode), fmt(r.updates), fmt(r.switch),
                 "-" if r.agent is None else str(r.agent), fmt(r.max_loss_before), fmt(r.max_loss_after),
                 fmt(r.loss_ratio, 2),
                 "-" if not math.isfinite(r.gap_min) else f"{r.gap_min:+.1f}, {r.gap_max:+.1f}",
                 fmt(r.q_at_switch), fmt(r.q_at_end), fmt_test(r.final_before), fmt_test(r.final_after),
                 fmt(r.rounds_after), fmt(r.return_after), fmt(r.stable_after, 2)]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def write_csv(rows, path):
    def g(v):
        return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) else f"{v:.6g}"

    def test(round_, field):
        return "" if round_ is None else f"{getattr(round_, field):.6g}"

    tmp = path + ".tmp"
    with open(tmp, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["label", "run_dir", "algorithm", "seed", "last_eval_episode", "updates", "switch_update",
                    "broken_agent", "max_loss_before", "max_loss_after", "loss_ratio", "gap_min", "gap_max",
                    "q_at_switch", "q_at_end", "final_before_return", "final_before_ci95", "final_before_stable",
                    "final_after_return", "final_after_ci95", "final_after_stable", "rounds_after",
                    "return_after", "stable_after"])
        for r in rows:
            w.writerow([r.label, r.run.run_dir, r.algorithm, r.seed, r.last_episode, r.updates,
                        "" if r.switch is None else r.switch, "" if r.agent is None else r.agent,
                        g(r.max_loss_before), g(r.max_loss_after), g(r.loss_ratio), g(r.gap_min), g(r.gap_max),
                        g(r.q_at_switch), g(r.q_at_end), test(r.final_before, "mean_return"),
                        test(r.final_before, "ci95"), test(r.final_before, "stable_fraction"),
                        test(r.final_after, "mean_return"), test(r.final_after, "ci95"),
                        test(r.final_after, "stable_fraction"), r.rounds_after, g(r.return_after),
                        g(r.stable_after)])
    os.replace(tmp, path)


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("--run", action="append", required=True, metavar="LABEL=RUN_DIR")
    parser.add_argument("--out", required=True, help="the Markdown table")
    parser.add_argument("--csv-out", help="the same as CSV")
    args = parser.parse_args(argv)
    try:
        rows = [BrokenAgentRow(label, run_dir) for label, run_dir in parse_labelled(args.run, "--run", "RUN_DIR")]
    except (RunDirError, LearnerCsvError, ValueError, KeyError) as e:
        print(f"rqf-broken-agent-table: {e}", file=sys.stderr)
        return 2
    tmp = args.out + ".tmp"
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(markdown(rows))
    os.replace(tmp, args.out)
    if args.csv_out:
        write_csv(rows, args.csv_out)
    print(f"rqf-broken-agent-table: {len(rows)} run(s) -> {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
