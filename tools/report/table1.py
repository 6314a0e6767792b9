"""Table I: team reward and fraction of episodes remaining stable, mean +- 95% CI over seeds, from the
final-test rounds (eval.csv rows with final_test = 1) at the end of each phase -- phase 0 is before the
malfunction, phase 1 after it -- in the paper's layout, the paper's numbers beside ours.

Our team reward is given in both readings of the paper's (readings.py): (a) the team scalar per episode, (b)
summed over the agents as well; a last row per algorithm says which reading, if any, puts our mean inside the
paper's 95% interval. The stable fraction's interval is the t interval clipped to [0, 1]
(seed_statistics.proportion_interval), printed "0.85 [0.60, 1.00]"; the paper's rows keep the paper's "± "."""

import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from paper_table import PAPER_SOURCE, PAPER_TABLE1  # noqa: E402
from readings import READINGS, agents_statement, group_agents, inside_interval, reading_label  # noqa: E402
from readings import readings_inside, team_return  # noqa: E402
from seed_statistics import format_proportion, mean_ci95, proportion_interval  # noqa: E402

PHASES = (("before", 0), ("after", 1))
# (metric, reading) of each cell: the reward in each reading, the stable fraction once (the same in both).
CELLS = tuple(("reward", r) for r in READINGS) + (("stable", None),)


class Cell:
    """One algorithm's metric in one phase over its seeds: mean, 95% half-width (None under 2 seeds), and the
    data behind it."""
    __slots__ = ("mean", "ci95", "n", "seeds", "episodes")

    def __init__(self, values, seeds, episodes):
        self.mean, self.ci95, self.n = mean_ci95(values)
        self.seeds, self.episodes = seeds, episodes

    def interval(self, metric):
        """(low, high), or None: the t interval, clipped to [0, 1] for the stable fraction."""
        if self.ci95 is None:
            return None
        if metric == "stable":
            return proportion_interval(self.mean, self.ci95)
        return self.mean - self.ci95, self.mean + self.ci95


def table1_cells(groups):
    """algorithm -> phase -> (metric, reading) -> Cell; reading None for the stable fraction."""
    cells = {}
    for algorithm, runs in groups.items():
        for phase_name, phase in PHASES:
            tests = [(run, run.final_test(phase)) for run in sorted(runs, key=lambda r: r.seed)]
            tests = [(run, t) for run, t in tests if t is not None]
            seeds, episodes = [run.seed for run, _ in tests], [t.episodes for _, t in tests]
            phase_cells = cells.setdefault(algorithm, {}).setdefault(phase_name, {})
            for metric, reading in CELLS:
                if metric == "reward":
                    values = [team_return(run, t.mean_return, reading) for run, t in tests]
                else:
                    values = [t.stable_fraction for _, t in tests]
                phase_cells[(metric, reading)] = Cell(values, seeds, episodes)
    return cells


def format_cell(mean, ci, digits):
    if mean is None:
        return "no data"
    if ci is None:
        return f"{mean:.{digits}f} (1 seed, no CI)"
    return f"{mean:.{digits}f} ± {ci:.{digits}f}"


def inside_paper(cell, paper, metric):
    """'yes' / 'no' / '' (no data or no paper row): our mean inside the paper's 95% interval."""
    if paper is None or cell.mean is None:
        return ""
    return "yes" if inside_interval(cell.mean, paper[metric]) else "no"


def table1_rows(cells, agents=None):
    """[(row label, before reward, before stable, after reward, after stable)]: ours in each reading, the
    paper's, and which reading puts ours inside the paper's interval. agents: {algorithm: number or None}."""
    agents = agents or {}
    rows = []
    for algorithm, phases in cells.items():
        n = max(phases[p][CELLS[0]].n for p, _ in PHASES)
        for reading in READINGS:
            row = [f"{algorithm} (ours, {n} seed{'s' if n != 1 else ''}), "
                   f"{reading_label(reading, agents.get(algorithm, 4))}"]
            for phase_name, _ in PHASES:
                reward, stable = phases[phase_name][("reward", reading)], phases[phase_name][("stable", None)]
                row += [format_cell(reward.mean, reward.ci95, 2), format_proportion(stable.mean, stable.ci95)]
            rows.append(row)
        paper = PAPER_TABLE1.get(algorithm)
        if paper:
            row = [f"{algorithm} (paper, 3 runs)"]
            for phase_name, _ in PHASES:
                for metric in ("reward", "stable"):
                    row.append(format_cell(*paper[phase_name][metric], 2))
            rows.append(row)
            row = [f"{algorithm}: which reading puts ours inside the paper's 95% interval"]
            for phase_name, _ in PHASES:
                row.append(readings_inside({r: phases[phase_name][("reward", r)].mean for r in READINGS},
                                           paper[phase_name]["reward"]))
                stable = inside_paper(phases[phase_name][("stable", None)], paper[phase_name], "stable")
                row.append(f"{stable} (the same in both)" if stable else "no data")
            rows.append(row)
    return rows


HEADER = ("", "Before: Team Reward", "Before: Remaining Stable", "After: Team Reward", "After: Remaining Stable")


def write_table1(groups, md_path, csv_path, png_path, notes):
    cells = table1_cells(groups)
    agents = {algorithm: group_agents(runs) for algorithm, runs in groups.items()}
    with open(csv_path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["algorithm", "phase", "metric", "reading", "agents", "mean", "ci95", "low", "high", "n_seeds",
                    "seeds", "test_episodes", "paper_mean", "paper_ci95", "inside_paper_ci95"])
        for algorithm, phases in cells.items():
            paper = PAPER_TABLE1.get(algorithm)
            for phase_name, _ in PHASES:
                for metric, reading in CELLS:
                    cell = phases[phase_name][(metric, reading)]
                    interval = cell.interval(metric)
                    paper_cell = paper[phase_name][metric] if paper else None
                    w.writerow([algorithm, phase_name, metric, reading or "a and b",
                                "" if reading != "b" or agents[algorithm] is None else agents[algorithm],
                                "" if cell.mean is None else repr(cell.mean),
                                "" if cell.ci95 is None else repr(cell.ci95),
                                "" if interval is None else repr(interval[0]),
                                "" if interval is None else repr(interval[1]), cell.n,
                                " ".join(map(str, cell.seeds)), " ".join(map(str, cell.episodes)),
                                "" if paper_cell is None else paper_cell[0],
                                "" if paper_cell is None else paper_cell[1],
                                inside_paper(cell, paper[phase_name] if paper else None, metric)])

    rows = table1_rows(cells, agents)
    lines = ["# Table I: average metrics with 95% confidence intervals over seeds", "",
             "Team reward and fraction of greedy test episodes never upside down, from the final test rounds at "
             "the end of each phase (before / after the malfunction); mean ± 95% CI over seeds (Student t, "
             "n - 1 degrees of freedom; for the stable fraction the t interval clipped to [0, 1], printed "
             f"as mean [low, high]). The paper's rows are from {PAPER_SOURCE}.", "",
             "The paper's \"team reward\" is given in two readings, neither of them proven (FACTS.md §11; "
             "tools/report/readings.py): **reading (a): the team scalar per episode** -- each env step's one "
             "reward, which every agent receives, summed over the episode's steps (what eval.csv's mean_return "
             "holds; a flip counts -100 once); **reading (b): summed over the agents as well** -- the number of "
             "agents times (a), as the authors' Mixed Q-Functionals code trains on R_total = sum_i r_i (a flip "
             "counts -100 per agent, -400 with four; the interval scales by the same factor). "
             + agents_statement(groups) + " The stable fraction is the same in both readings. The last row of "
             "each algorithm says which reading puts our mean inside the paper's mean ± its 95% half-width.", "",
             "| | Before Malfunction | | After Malfunction | |",
             "|---|---|---|---|---|",
             "| | Team Reward | Remaining Stable | Team Reward | Remaining Stable |"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    lines += ["", "## Data behind our rows", ""]
    for algorithm, phases in cells.items():
        for phase_name, _ in PHASES:
            cell = phases[phase_name][CELLS[0]]
            lines.append(f"- {algorithm}, {phase_name} the malfunction: {cell.n} seed(s) {cell.seeds}, "
                         f"test episodes per seed {cell.episodes}")
    lines += ["", "## Missing data and differences from the paper's protocol", ""]
    lines += [f"- {n}" for n in notes] if notes else ["- none"]
    with open(md_path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")

    fig, ax = plt.subplots(figsize=(15, 0.8 + 0.42 * (len(rows) + 2)))
    ax.axis("off")
    table = ax.table(cellText=rows, colLabels=HEADER, loc="center", cellLoc="center",
                     colWidths=[0.40, 0.15, 0.15, 0.15, 0.15])
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.scale(1, 1.5)
    for (r, _), cell in table.get_celld().items():
        if r > 0 and "(paper," in rows[r - 1][0]:
            cell.set_facecolor("#eeeeee")
        elif r > 0 and "which reading" in rows[r - 1][0]:
            cell.set_facecolor("#fff6d5")
    ax.set_title("Table I: mean ± 95% CI over seeds (stable: mean [CI clipped to 0-1]); our team reward in both "
                 "readings, (a) the team scalar per episode and (b) summed over the agents (grey rows: the paper's)",
                 fontsize=10)
    fig.tight_layout()
    fig.savefig(png_path, dpi=150)
    plt.close(fig)
    return cells
