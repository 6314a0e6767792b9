"""Recovery time: how many training episodes after the malfunction a run's greedy team reward takes to come
back near its level before it.

For one run with the malfunction at episode M (the first of its schedule):
  level      = the mean greedy reward of the periodic eval rounds of the last 500 episodes before M
               (global_episode in [M - 500, M));
  threshold  = level - 0.2 |level|: 80% of the level when it is positive; for a negative level, 20% worse
               than it (80% of a negative reward would demand more than the level itself);
  recovered  at the first periodic round k after M whose running mean over 3 rounds (rounds k-2..k, those
               after M only, so the first windows are shorter) reaches the threshold;
  recovery time = global_episode of round k - M. None ("not recovered") when no round does.
Per group: the mean over the recovered seeds with its 95% interval (Student t) clipped at 0, as
"233 [0, 807]": a recovery time is not negative, and with three seeds the t interval's lower end often is (a
bootstrap over three values would be no better founded); and how many seeds recovered."""

import csv
import os

from seed_statistics import mean_ci95

LEVEL_EPISODES = 500
WINDOW_ROUNDS = 3
FRACTION = 0.8


class Recovery:
    __slots__ = ("level", "threshold", "episodes", "round")

    def __init__(self, level, threshold, episodes, round_id):
        self.level = level
        self.threshold = threshold
        self.episodes = episodes  # None: not recovered
        self.round = round_id


def recovery(run):
    """Recovery of one RunData, or None when it has no malfunction or no rounds in the level's window."""
    if not run.malfunctions:
        return None
    cut = run.malfunctions[0]
    periodic = run.periodic_rounds()
    before = [r.mean_return for r in periodic if cut - LEVEL_EPISODES <= r.global_episode < cut]
    if not before:
        return None
    level = sum(before) / len(before)
    threshold = level - (1 - FRACTION) * abs(level)
    after = [r for r in periodic if r.global_episode > cut]
    for k, r in enumerate(after):
        window = after[max(0, k - WINDOW_ROUNDS + 1):k + 1]
        if sum(w.mean_return for w in window) / len(window) >= threshold:
            return Recovery(level, threshold, r.global_episode - cut, r.round)
    return Recovery(level, threshold, None, None)


def recovery_cell(mean, ci):
    """'mean [low, high]': the 95% interval of a duration, clipped at 0 below."""
    return f"{mean:.0f} [{max(0.0, mean - ci):.0f}, {mean + ci:.0f}]"


def write_recovery(groups, md_path, csv_path):
    """recovery.md (per group: mean +- CI over recovered seeds, n recovered of n) and recovery.csv (per run)."""
    rows, lines = [], ["| | recovery time (episodes after the malfunction): mean [95% CI, clipped at 0] | recovered | "
                       "per seed |", "|---|---|---|---|"]
    for label, runs in groups.items():
        per_seed = []
        for run in runs:
            rec = recovery(run)
            per_seed.append((run.seed, rec))
            rows.append([label, run.seed, "" if rec is None else f"{rec.level:.6g}",
                         "" if rec is None else f"{rec.threshold:.6g}",
                         "" if rec is None or rec.episodes is None else rec.episodes,
                         "no data" if rec is None else ("recovered" if rec.episodes is not None else "not recovered")])
        recovered = [rec.episodes for _, rec in per_seed if rec is not None and rec.episodes is not None]
        measured = [rec for _, rec in per_seed if rec is not None]
        mean, ci, n = mean_ci95(recovered)
        if mean is None:
            cell = "not recovered" if measured else "no data"
        elif ci is None:
            cell = f"{mean:.0f} (1 seed, no CI)"
        else:
            cell = recovery_cell(mean, ci)
        seeds = ", ".join(f"seed {s}: " + ("no data" if rec is None else
                                          ("not recovered" if rec.episodes is None else str(rec.episodes)))
                          for s, rec in per_seed)
        lines.append(f"| {label} | {cell} | {n} of {len(measured)} | {seeds} |")
    lines.append("")
    lines.append(f"Recovered: the running mean of the greedy reward over {WINDOW_ROUNDS} eval rounds after the "
                 f"malfunction reaches level - {1 - FRACTION:.1f}|level|, level = the mean of the rounds of the "
                 f"last {LEVEL_EPISODES} episodes before it (tools/report/recovery.py). The interval is Student's t "
                 f"over the recovered seeds, clipped at 0 (a duration is not negative).")
    for path, write in ((md_path, lambda f: f.write("\n".join(lines) + "\n")),
                        (csv_path, lambda f: csv.writer(f).writerows(
                            [["group", "seed", "level", "threshold", "recovery_episodes", "status"]] + rows))):
        with open(path + ".tmp", "w", newline="", encoding="utf-8") as f:
            write(f)
        os.replace(path + ".tmp", path)
    return lines
