#!/usr/bin/python3
"""rqf-strength-table: the learning-strength screening, one row per run and one per setting and arm over seeds.

  rqf-strength-table --run LABEL=RUN_DIR [LABEL=RUN_DIR ...] --out FILE.md [--csv-out FILE.csv]
                     [--up-to-episode N]

LABEL names the setting; runs with the same label and algorithm are seeds of one arm (IQF, RQF or SUM), and
their rows are summarised as mean ± 95% CI (Student's t over seeds; a single seed has no interval; for the two
stable fractions the t interval clipped to [0, 1], printed "0.85 [0.21, 1.00]"). Per run,
from its CSVs:
  - stable, return: the greedy stable fraction and mean return of the last 5 periodic evaluation rounds
    (eval.csv, the mean over the rounds of each round's value);
  - speed: the mean forward speed of the last 500 training episodes, r_forward / length (m/s: r_forward is the
    episode's sum of Δx/dt, so its per-step mean is the mean velocity; train.csv);
  - flips/100: training episodes that ended upside down per 100, over the last 1,000 training episodes;
  - max loss: the largest logged loss (learner.csv), in the run's reward units (scaled by learner.reward_scale);
  - final stable, final return: the greedy stable fraction and mean return of the final test before any
    malfunction (evaluation.final_test_episodes, e.g. 1,000 episodes at episode 5,000), "–" for a run without
    one (a run that had none in the seeds' mean: the mean is over the seeds that have one).
--up-to-episode N reads each run as if it had stopped at training episode N (rounds, training episodes and
learner.csv rows up to there): the first phase of a longer run, e.g. a scaled run's 5,000 episodes before its
malfunction.

Exit codes: 0 written; 2 bad input (a missing run directory or CSV, a bad LABEL=DIR); 1 anything else.
"""

import argparse
import csv
import math
import os
import sys

from learner_curves import LearnerCsvError, LearnerCurve, parse_labelled
from run_data import RunData, RunDirError, read_csv_rows
from seed_statistics import mean_ci95, proportion_interval

LAST_ROUNDS = 5
SPEED_EPISODES = 500
FLIP_EPISODES = 1000


def read_train(run_dir):
    return read_csv_rows(run_dir, "train.csv")


class StrengthRow:
    def __init__(self, label, run_dir, up_to_episode=None):
        self.label = label
        self.run = RunData(run_dir)
        self.algorithm = self.run.algorithm
        self.seed = self.run.seed
        rounds = [r for r in self.run.periodic_rounds()
                  if up_to_episode is None or r.global_episode <= up_to_episode][-LAST_ROUNDS:]
        self.last_episode = rounds[-1].global_episode if rounds else 0
        self.stable = sum(r.stable_fraction for r in rounds) / len(rounds) if rounds else math.nan
        self.greedy_return = sum(r.mean_return for r in rounds) / len(rounds) if rounds else math.nan
        train = [r for r in read_train(run_dir)
                 if up_to_episode is None or int(r["global_episode"]) <= up_to_episode]
        speeds = [float(r["r_forward"]) / int(r["length"]) for r in train[-SPEED_EPISODES:] if int(r["length"]) > 0]
        self.speed = sum(speeds) / len(speeds) if speeds else math.nan
        flips = train[-FLIP_EPISODES:]
        self.flips_per_100 = 100.0 * sum(int(r["flipped"]) for r in flips) / len(flips) if flips else math.nan
        path = os.path.join(run_dir, "learner.csv")
        LearnerCurve(label, path)  # a learner.csv at all (the error names what is wrong)
        with open(path, newline="", encoding="utf-8") as f:
            learner = list(csv.DictReader(f))
        steps = sum(int(r["length"]) for r in train)  # the env steps of those episodes
        learner = [r for r in learner if up_to_episode is None or int(r["env_steps"]) <= steps] or learner[:1]
        self.updates = int(learner[-1]["updates"])
        self.max_loss = max(v for v in (float(r["loss"]) for r in learner) if math.isfinite(v))
        final = self.run.final_test(0)
        if final is not None and up_to_episode is not None and final.global_episode > up_to_episode:
            final = None
        self.final_stable = final.stable_fraction if final is not None else math.nan
        self.final_return = final.mean_return if final is not None else math.nan


METRICS = (("stable", "stable (last 5)", 2), ("greedy_return", "return (last 5)", 1), ("speed", "speed m/s", 2),
           ("flips_per_100", "flips/100 train", 1), ("max_loss", "max loss", 3),
           ("final_stable", "final test stable", 2), ("final_return", "final test return", 1))
PROPORTIONS = ("stable", "final_stable")  # fractions: their interval over seeds is clipped to [0, 1]


def fmt(value, digits):
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return f"{value:.{digits}g}" if digits == 3 else f"{value:.{digits}f}"


def summary(rows):
    """(label, algorithm, seeds, {metric: (mean, half)}) per setting and arm, in first-seen order."""
    groups = {}
    for r in rows:
        groups.setdefault((r.label, r.algorithm), []).append(r)
    out = []
    for (label, algorithm), members in groups.items():
        stats = {}
        for m, _, _ in METRICS:
            values = [getattr(r, m) for r in members if not math.isnan(getattr(r, m))]
            stats[m] = mean_ci95(values)[:2] if values else (math.nan, None)
        out.append((label, algorithm, sorted(r.seed for r in members), stats))
    return out


def write(rows, md_path, csv_path=None):
    lines = ["Per run:", "", "| setting | arm | seed | episodes | updates | " +
             " | ".join(h for _, h, _ in METRICS) + " |", "|" + "---|" * (5 + len(METRICS))]
    for r in rows:
        lines.append(f"| {r.label} | {r.algorithm} | {r.seed} | {r.last_episode:,} | {r.updates:,} | " +
                     " | ".join(fmt(getattr(r, m), d) for m, _, d in METRICS) + " |")
    lines += ["", "Per setting and arm, mean ± 95% CI over seeds (Student's t; for the stable fractions clipped to "
              "[0, 1], as mean [low, high]):", "",
              "| setting | arm | seeds | " + " | ".join(h for _, h, _ in METRICS) + " |",
              "|" + "---|" * (3 + len(METRICS))]
    for label, algorithm, seeds, stats in summary(rows):
        cells = []
        for m, _, d in METRICS:
            mean, half = stats[m]
            if half is None:
                cells.append(fmt(mean, d))
            elif m in PROPORTIONS:
                low, high = proportion_interval(mean, half)
                cells.append(f"{fmt(mean, d)} [{fmt(low, d)}, {fmt(high, d)}]")
            else:
                cells.append(f"{fmt(mean, d)} ± {fmt(half, d)}")
        lines.append(f"| {label} | {algorithm} | {', '.join(map(str, seeds))} | " + " | ".join(cells) + " |")
    with open(md_path + ".tmp", "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")
    os.replace(md_path + ".tmp", md_path)
    if csv_path:
        with open(csv_path + ".tmp", "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["label", "algorithm", "seed", "run_dir", "last_episode", "updates"] + [m for m, _, _ in METRICS])
            for r in rows:
                w.writerow([r.label, r.algorithm, r.seed, r.run.run_dir, r.last_episode, r.updates] +
                           [f"{getattr(r, m):.6g}" for m, _, _ in METRICS])
        os.replace(csv_path + ".tmp", csv_path)


def main(argv=None):
    parser = argparse.ArgumentParser(prog="rqf-strength-table", description=__doc__.split("\n\n")[0])
    parser.add_argument("--run", nargs="+", required=True, metavar="LABEL=RUN_DIR", help="run directories")
    parser.add_argument("--out", required=True, metavar="FILE.md", help="the Markdown tables")
    parser.add_argument("--csv-out", metavar="FILE.csv", help="the per-run rows as CSV")
    parser.add_argument("--up-to-episode", type=int, metavar="N", help="read each run up to training episode N")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    try:
        rows = [StrengthRow(label, run_dir, args.up_to_episode)
                for label, run_dir in parse_labelled(args.run, "--run", "RUN_DIR")]
    except (RunDirError, LearnerCsvError, KeyError, ValueError) as e:
        print(f"rqf-strength-table: {e}", file=sys.stderr)
        return 2
    write(rows, args.out, args.csv_out)
    print(f"rqf-strength-table: wrote {os.path.abspath(args.out)}"
          + (f" and {os.path.abspath(args.csv_out)}" if args.csv_out else ""))
    return 0


if __name__ == "__main__":
    sys.exit(main())
