#!/usr/bin/python3
"""rqf-ablation-table: one row per run of a screening ablation, from its learner.csv and eval.csv.

  rqf-ablation-table --run LABEL=RUN_DIR [LABEL=RUN_DIR ...] --out FILE.md [--csv-out FILE.csv]

Per run: the updates done, the largest logged loss and the first update whose loss passed 1e4 (the mark of
divergence), the mean predicted Q per agent (team Q / agents) and the maximisation gap (mean over agents of
target_max_j - q_j) at the last logged row, the mean square of the greedy action a'* over agents at the last
row (1/3 for uniform actions, 1 with every component at a bound), and the greedy team reward of the last 5
periodic evaluation rounds (their mean, and each round's mean return). The config's learner settings that are
not the paper's are listed per run (paper_settings.py), so a row says what it changed.

Exit codes: 0 written; 2 bad input (a missing run directory or learner.csv, a bad LABEL=DIR); 1 anything else.
"""

import argparse
import csv
import math
import os
import sys

from learner_curves import LearnerCsvError, LearnerCurve, parse_labelled
import paper_settings
from run_data import RunData, RunDirError

LAST_ROUNDS = 5
DIVERGENCE_LOSS = 1e4


class AblationRow:
    def __init__(self, label, run_dir):
        self.label = label
        self.run = RunData(run_dir)
        self.curve = LearnerCurve(label, os.path.join(run_dir, "learner.csv"))
        c = self.curve.columns
        self.updates = int(self.curve.updates[-1])
        self.max_loss = max(v for v in c["loss"] if math.isfinite(v))
        self.first_divergent_update = self.curve.first_update_above("loss", DIVERGENCE_LOSS)
        self.last_q = c["mean_q"][-1]
        gap = self.curve.maximisation_gap()
        self.last_gap = None if gap is None else gap[-1]
        greedy = self.curve.greedy_square()
        self.last_greedy_a2 = None if not greedy else sum(v[-1] for v in greedy.values()) / len(greedy)
        rounds = self.run.periodic_rounds()[-LAST_ROUNDS:]
        self.last_returns = [r.mean_return for r in rounds]
        self.last_episode = rounds[-1].global_episode if rounds else 0
        self.departures = paper_settings.departures(self.run.config)

    def mean_last_return(self):
        return sum(self.last_returns) / len(self.last_returns) if self.last_returns else None


def fmt(value, digits=3):
    if value is None:
        return "–"
    if isinstance(value, int):
        return f"{value:,}"
    return f"{value:.{digits}g}"


HEADER = ("variant", "updates", "max loss", "first update loss > 1e4", "mean Q_j (end)", "maximisation gap (end)",
          "greedy a'*² (end)", f"greedy reward, last {LAST_ROUNDS} rounds", "departures from the paper")


def write_table(rows, md_path, csv_path=None):
    lines = ["| " + " | ".join(HEADER) + " |", "|" + "---|" * len(HEADER)]
    for r in rows:
        returns = "–" if not r.last_returns else (
            f"{r.mean_last_return():.1f} ({', '.join(f'{v:.0f}' for v in r.last_returns)}; to ep. {r.last_episode:,})")
        lines.append("| " + " | ".join([
            r.label, fmt(r.updates), fmt(r.max_loss), "never" if r.first_divergent_update is None else
            fmt(int(r.first_divergent_update)), fmt(r.last_q), fmt(r.last_gap), fmt(r.last_greedy_a2, 2), returns,
            "; ".join(r.departures) or "none"]) + " |")
    with open(md_path + ".tmp", "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(md_path + ".tmp", md_path)
    if csv_path:
        with open(csv_path + ".tmp", "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["label", "run_dir", "updates", "max_loss", "first_update_loss_above_1e4", "last_mean_q",
                        "last_maximisation_gap", "last_greedy_a2", "mean_greedy_return_last_rounds",
                        "greedy_returns_last_rounds", "departures"])
            for r in rows:
                w.writerow([r.label, r.run.run_dir, r.updates, f"{r.max_loss:.6g}",
                            "" if r.first_divergent_update is None else int(r.first_divergent_update),
                            f"{r.last_q:.6g}", "" if r.last_gap is None else f"{r.last_gap:.6g}",
                            "" if r.last_greedy_a2 is None else f"{r.last_greedy_a2:.6g}",
                            "" if r.mean_last_return() is None else f"{r.mean_last_return():.6g}",
                            " ".join(f"{v:.6g}" for v in r.last_returns), "; ".join(r.departures)])
        os.replace(csv_path + ".tmp", csv_path)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="rqf-ablation-table", description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", nargs="+", required=True, metavar="LABEL=RUN_DIR", help="run directories")
    parser.add_argument("--out", required=True, metavar="FILE.md", help="the Markdown table")
    parser.add_argument("--csv-out", metavar="FILE.csv", help="the same rows as CSV")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    try:
        rows = [AblationRow(label, run_dir) for label, run_dir in parse_labelled(args.run, "--run", "RUN_DIR")]
    except (RunDirError, LearnerCsvError) as e:
        print(f"rqf-ablation-table: {e}", file=sys.stderr)
        return 2
    write_table(rows, args.out, args.csv_out)
    print(f"rqf-ablation-table: wrote {os.path.abspath(args.out)}"
          + (f" and {os.path.abspath(args.csv_out)}" if args.csv_out else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
