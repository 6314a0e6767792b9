"""Table I: team reward and fraction of episodes remaining stable, mean +- 95% CI over seeds, from the
final-test rounds (eval.csv rows with final_test = 1) at the end of each phase -- phase 0 is before the
malfunction, phase 1 after it -- in the paper's layout, the paper's numbers beside ours."""

import csv

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from paper_table import PAPER_SOURCE, PAPER_TABLE1  # noqa: E402
from seed_statistics import mean_ci95  # noqa: E402

PHASES = (("before", 0), ("after", 1))
METRICS = (("reward", "mean_return"), ("stable", "stable_fraction"))


def table1_cells(groups):
    """algorithm -> phase -> metric -> (mean, ci95 or None, n_seeds, seeds, test episodes per seed)."""
    cells = {}
    for algorithm, runs in groups.items():
        for phase_name, phase in PHASES:
            tests = [(run.seed, run.final_test(phase)) for run in sorted(runs, key=lambda r: r.seed)]
            tests = [(seed, t) for seed, t in tests if t is not None]
            for metric, column in METRICS:
                values = [getattr(t, column) for _, t in tests]
                mean, ci, n = mean_ci95(values)
                cells.setdefault(algorithm, {}).setdefault(phase_name, {})[metric] = (
                    mean, ci, n, [s for s, _ in tests], [t.episodes for _, t in tests])
    return cells


def format_cell(mean, ci, digits):
    if mean is None:
        return "no data"
    if ci is None:
        return f"{mean:.{digits}f} (1 seed, no CI)"
    return f"{mean:.{digits}f} ± {ci:.{digits}f}"


def table1_rows(cells):
    """[(row label, before reward, before stable, after reward, after stable)], ours then the paper's."""
    rows = []
    for algorithm, phases in cells.items():
        n = max(phases[p]["reward"][2] for p, _ in PHASES)
        row = [f"{algorithm} (ours, {n} seed{'s' if n != 1 else ''})"]
        for phase_name, _ in PHASES:
            for metric, _ in METRICS:
                mean, ci, _, _, _ = phases[phase_name][metric]
                row.append(format_cell(mean, ci, 2))
        rows.append(row)
        paper = PAPER_TABLE1.get(algorithm)
        if paper:
            row = [f"{algorithm} (paper, 3 runs)"]
            for phase_name, _ in PHASES:
                for metric, _ in METRICS:
                    row.append(format_cell(*paper[phase_name][metric], 2))
            rows.append(row)
    return rows


HEADER = ("", "Before: Team Reward", "Before: Remaining Stable", "After: Team Reward", "After: Remaining Stable")


def write_table1(groups, md_path, csv_path, png_path, notes):
    cells = table1_cells(groups)
    with open(csv_path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["algorithm", "phase", "metric", "mean", "ci95", "n_seeds", "seeds", "test_episodes"])
        for algorithm, phases in cells.items():
            for phase_name, _ in PHASES:
                for metric, _ in METRICS:
                    mean, ci, n, seeds, episodes = phases[phase_name][metric]
                    w.writerow([algorithm, phase_name, metric, "" if mean is None else repr(mean),
                                "" if ci is None else repr(ci), n, " ".join(map(str, seeds)),
                                " ".join(map(str, episodes))])

    rows = table1_rows(cells)
    lines = ["# Table I: average metrics with 95% confidence intervals over seeds", "",
             "Team reward and fraction of greedy test episodes never upside down, from the final test rounds at "
             "the end of each phase (before / after the malfunction); mean ± 95% CI over seeds (Student t, "
             f"n - 1 degrees of freedom). The paper's rows are from {PAPER_SOURCE}.", "",
             "| | Before Malfunction | | After Malfunction | |",
             "|---|---|---|---|---|",
             "| | Team Reward | Remaining Stable | Team Reward | Remaining Stable |"]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    lines += ["", "## Data behind our rows", ""]
    for algorithm, phases in cells.items():
        for phase_name, _ in PHASES:
            _, _, n, seeds, episodes = phases[phase_name]["reward"]
            lines.append(f"- {algorithm}, {phase_name} the malfunction: {n} seed(s) {seeds}, "
                         f"test episodes per seed {episodes}")
    lines += ["", "## Missing data and differences from the paper's protocol", ""]
    lines += [f"- {n}" for n in notes] if notes else ["- none"]
    with open(md_path, "w", encoding="utf-8") as f:
        f.write("\n".join(lines) + "\n")

    fig, ax = plt.subplots(figsize=(11, 0.6 + 0.42 * (len(rows) + 2)))
    ax.axis("off")
    table = ax.table(cellText=rows, colLabels=HEADER, loc="center", cellLoc="center")
    table.auto_set_font_size(False)
    table.set_fontsize(8)
    table.scale(1, 1.5)
    for (r, _), cell in table.get_celld().items():
        if r > 0 and "paper" in rows[r - 1][0]:
            cell.set_facecolor("#eeeeee")
    ax.set_title("Table I: mean ± 95% CI over seeds (grey rows: the paper's)", fontsize=10)
    fig.tight_layout()
    fig.savefig(png_path, dpi=150)
    plt.close(fig)
    return cells
