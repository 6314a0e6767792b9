"""Recovery time: how many training episodes after the malfunction a run's greedy team reward takes to come
back near its level before it.

For one run with the malfunction at episode M (the first of its schedule):
  level      = the mean greedy reward of the periodic eval rounds of the last 500 episodes before M
               (global_episode in [M - 500, M)), e.g. [29,500, 30,000) on the paper's 60,000-episode schedule;
  threshold  = level - 0.2 |level|: 80% of the level when it is positive. For a negative level the same rule
               asks for at most 20% worse than it (80% of a negative reward would demand more than the level
               itself); recovery.md says so and names the seeds whose level was negative;
  recovered  at the first periodic round k after M (global_episode > M) whose running mean over 3 full rounds
               (rounds k-2..k, all three after M) reaches the threshold. The mean is first taken at the third
               round after M: a window of one or two 20-episode rounds is not one, since one lucky round would
               count as recovered. With a round every 100 episodes the earliest recovery is at 300;
  recovery time = global_episode of round k - M. "Not recovered" when no full window reaches the threshold;
               no data when fewer than 3 rounds follow M (a run stopped early) or no round lies in the level's
               window.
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
    __slots__ = ("level", "threshold", "episodes", "round", "rounds_after")

    def __init__(self, level, threshold, episodes, round_id, rounds_after):
        self.level = level
        self.threshold = threshold
        self.episodes = episodes  # None: not recovered (or too few rounds after the malfunction)
        self.round = round_id
        self.rounds_after = rounds_after  # periodic rounds after the malfunction

    @property
    def negative_level(self):
        return self.level < 0

    @property
    def measured(self):
        """True iff at least one full window follows the malfunction, so "not recovered" is a finding."""
        return self.rounds_after >= WINDOW_ROUNDS

    def status(self):
        if self.episodes is not None:
            return "recovered"
        if not self.measured:
            return f"fewer than {WINDOW_ROUNDS} rounds after the malfunction"
        return "not recovered"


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
    for k in range(WINDOW_ROUNDS - 1, len(after)):
        window = after[k - WINDOW_ROUNDS + 1:k + 1]
        if sum(w.mean_return for w in window) / WINDOW_ROUNDS >= threshold:
            return Recovery(level, threshold, after[k].global_episode - cut, after[k].round, len(after))
    return Recovery(level, threshold, None, None, len(after))


def recovery_cell(mean, ci):
    """'mean [low, high]': the 95% interval of a duration, clipped at 0 below."""
    return f"{mean:.0f} [{max(0.0, mean - ci):.0f}, {mean + ci:.0f}]"


def seed_cell(seed, rec):
    """'seed 2: 300', 'seed 3: not recovered', with the level named where it was negative."""
    if rec is None:
        return f"seed {seed}: no data"
    text = f"seed {seed}: " + (str(rec.episodes) if rec.episodes is not None else rec.status())
    if rec.negative_level:
        text += f" (negative level {rec.level:.1f}: threshold {rec.threshold:.1f})"
    return text


def write_recovery(groups, md_path, csv_path):
    """recovery.md (per group: mean +- CI over recovered seeds, n recovered of n measured) and recovery.csv (per
    run)."""
    rows, lines = [], ["| | recovery time (episodes after the malfunction): mean [95% CI, clipped at 0] | recovered | "
                       "per seed |", "|---|---|---|---|"]
    negative = []
    for label, runs in groups.items():
        per_seed = []
        for run in runs:
            rec = recovery(run)
            per_seed.append((run.seed, rec))
            if rec is not None and rec.negative_level:
                negative.append(f"{label} seed {run.seed} (level {rec.level:.1f}, threshold {rec.threshold:.1f})")
            rows.append([label, run.seed, "" if rec is None else f"{rec.level:.6g}",
                         "" if rec is None else f"{rec.threshold:.6g}",
                         "" if rec is None else int(rec.negative_level),
                         "" if rec is None else rec.rounds_after,
                         "" if rec is None or rec.episodes is None else rec.episodes,
                         "no data" if rec is None else rec.status()])
        recovered = [rec.episodes for _, rec in per_seed if rec is not None and rec.episodes is not None]
        measured = [rec for _, rec in per_seed if rec is not None and rec.measured]
        mean, ci, n = mean_ci95(recovered)
        if mean is None:
            cell = "not recovered" if measured else "no data"
        elif ci is None:
            cell = f"{mean:.0f} (1 seed, no CI)"
        else:
            cell = recovery_cell(mean, ci)
        seeds = ", ".join(seed_cell(s, rec) for s, rec in per_seed)
        lines.append(f"| {label} | {cell} | {n} of {len(measured)} | {seeds} |")
    lines.append("")
    lines.append(f"Recovered: the running mean of the greedy reward over {WINDOW_ROUNDS} full eval rounds after the "
                 f"malfunction (the first mean at the third round after it, so one or two lucky rounds "
                 f"do not count) reaches level - {1 - FRACTION:.1f}|level|, level = the mean of the rounds of the "
                 f"last {LEVEL_EPISODES} episodes before it (tools/report/recovery.py). For a negative level that "
                 f"threshold is {100 * (1 - FRACTION):.0f}% worse than the level (80% of a negative reward would "
                 f"ask more than the level itself); negative levels: "
                 + ("; ".join(negative) if negative else "none") + ". The interval is Student's t over the "
                 "recovered seeds, clipped at 0 (a duration is not negative); \"of\" counts the seeds with at "
                 f"least {WINDOW_ROUNDS} rounds after the malfunction.")
    for path, write in ((md_path, lambda f: f.write("\n".join(lines) + "\n")),
                        (csv_path, lambda f: csv.writer(f).writerows(
                            [["group", "seed", "level", "threshold", "negative_level", "rounds_after",
                              "recovery_episodes", "status"]] + rows))):
        with open(path + ".tmp", "w", newline="", encoding="utf-8") as f:
            write(f)
        os.replace(path + ".tmp", path)
    return lines
