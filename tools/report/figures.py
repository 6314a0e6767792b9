"""Fig. 2 (greedy team reward against training episodes, mean over seeds with a 95% CI band, the
malfunction marked, each phase's final test a diamond with its interval) and Fig. 3 (x-y trajectories of greedy episodes before and after the malfunction)."""

import csv
import os

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402

from seed_statistics import mean_ci95  # noqa: E402

COLORS = {"IQF": "tab:blue", "RQF": "tab:red", "SUM": "tab:green", "RQF_C0": "tab:orange"}


def color(algorithm, index):
    return COLORS.get(algorithm, f"C{index + 2}")


def fig2_series(runs):
    """[(episode, mean, ci95 or None, n_seeds)] of one algorithm's periodic eval rounds, grouped by the
    round's training episode. A point where only some seeds have data (an unfinished run) keeps the seeds it
    has; n_seeds says how many."""
    by_episode = {}
    for run in runs:
        for r in run.periodic_rounds():
            by_episode.setdefault(r.global_episode, []).append(r.mean_return)
    return [(ep, *mean_ci95(values)) for ep, values in sorted(by_episode.items())]


def fig2_final_tests(runs):
    """[(episode, mean, ci95 or None, n_seeds)] of one algorithm's final tests, one per phase, each plotted at
    the mean over seeds of the episode it was taken at (the seeds' tests of one phase may differ by a few)."""
    points = []
    for phase in sorted({r.phase for run in runs for r in run.rounds if r.final_test}):
        tests = [t for t in (run.final_test(phase) for run in runs) if t is not None]
        if tests:
            ep = sum(t.global_episode for t in tests) / len(tests)
            points.append((ep, *mean_ci95([t.mean_return for t in tests])))
    return points


def write_fig2(groups, malfunctions, csv_path, png_path, notes):
    with open(csv_path, "w", newline="", encoding="utf-8") as f:
        w = csv.writer(f)
        w.writerow(["algorithm", "global_episode", "mean_return", "ci95", "n_seeds", "final_test"])
        for algorithm, runs in groups.items():
            rows = [(ep, mean, ci, n, 0) for ep, mean, ci, n in fig2_series(runs)]
            rows += [(ep, mean, ci, n, 1) for ep, mean, ci, n in fig2_final_tests(runs)]
            for ep, mean, ci, n, final in sorted(rows, key=lambda r: (r[0], r[4])):
                w.writerow([algorithm, f"{ep:g}", f"{mean:.6f}", "" if ci is None else f"{ci:.6f}", n, final])

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for i, (algorithm, runs) in enumerate(groups.items()):
        series = fig2_series(runs)
        if not series:
            continue
        eps = [s[0] for s in series]
        means = [s[1] for s in series]
        c = color(algorithm, i)
        seeds = sorted(r.seed for r in runs)
        ax.plot(eps, means, color=c, lw=1.4, label=f"{algorithm} ({len(seeds)} seed{'s' if len(seeds) != 1 else ''})")
        with_ci = [s for s in series if s[2] is not None]
        if with_ci:
            ax.fill_between([s[0] for s in with_ci], [s[1] - s[2] for s in with_ci],
                            [s[1] + s[2] for s in with_ci], color=c, alpha=0.2, lw=0)
    # The final tests: a diamond with its interval per algorithm and phase, side by side around the test's
    # episode (the algorithms' tests share it), in the colour of the algorithm's curve.
    totals = [r.total_episodes for runs in groups.values() for r in runs if r.total_episodes > 0]
    span = max(totals) if totals else max([1] + [r.global_episode for rs in groups.values() for x in rs
                                                 for r in x.rounds])
    marked = False
    for i, (algorithm, runs) in enumerate(groups.items()):
        dodge = (i - (len(groups) - 1) / 2) * 0.012 * span
        for ep, mean, ci, n in fig2_final_tests(runs):
            ax.errorbar([ep + dodge], [mean], yerr=None if ci is None else [[ci], [ci]], fmt="D",
                        color=color(algorithm, i), ms=5, mec="k", mew=0.6, capsize=2, elinewidth=1)
            marked = True
    if marked:
        ax.plot([], [], "D", color="grey", mec="k", mew=0.6, ms=5, label="final test (mean, 95% CI)")
    for k, ep in enumerate(malfunctions):
        ax.axvline(ep, color="k", ls="--", lw=1, label="malfunction" if k == 0 else None)
    if totals:  # the whole schedule, so that an unfinished run shows where it stopped (and the last test)
        ax.set_xlim(0, max(totals) * (1.04 if marked else 1.0))
    ax.set_xlabel("training episodes")
    ax.set_ylabel("team reward (greedy evaluation)")
    ax.set_title("Fig. 2: team reward, mean over seeds, 95% CI band (Student t)", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if notes:  # missing data stays visible on the figure; the full list is in notes.txt and table1.md
        shown = notes[:4] + ([f"... and {len(notes) - 4} more (notes.txt)"] if len(notes) > 4 else [])
        fig.text(0.01, 0.01, "\n".join(shown), fontsize=6, va="bottom", color="dimgray")
        fig.subplots_adjust(bottom=0.14 + 0.025 * len(shown))
    fig.savefig(png_path, dpi=130)
    plt.close(fig)


def fig3_selection(runs, before_malfunction, limit=10):
    """Up to `limit` trajectories of one algorithm: the kept episodes of the chosen round of each run, seeds
    in ascending order, until `limit` are taken. Returns ([(seed, round, episode, xs, ys)], rounds_used)."""
    chosen, rounds = [], []
    for run in sorted(runs, key=lambda r: r.seed):
        if len(chosen) >= limit:
            break
        r = run.trajectory_round(before_malfunction)
        if r is None:
            continue
        rounds.append((run.seed, r.round, r.global_episode))
        for episode, (xs, ys) in run.trajectories(r.round).items():
            if len(chosen) >= limit:
                break
            chosen.append((run.seed, r.round, episode, xs, ys))
    return chosen, rounds


def write_fig3(groups, png_path, notes):
    fig, axes = plt.subplots(1, 2, figsize=(10, 4.6))
    xs_all, ys_all = [], []
    for panel, (ax, before) in enumerate(zip(axes, (True, False))):
        for i, (algorithm, runs) in enumerate(groups.items()):
            chosen, rounds = fig3_selection(runs, before)
            c = color(algorithm, i)
            for k, (_, _, _, xs, ys) in enumerate(chosen):
                xs_all += xs
                ys_all += ys
                ax.plot(xs, ys, color=c, lw=0.9, alpha=0.8,
                        label=f"{algorithm}: {len(chosen)} episodes" if k == 0 else None)
                ax.plot(xs[-1], ys[-1], "o", color=c, ms=2.5)
            if not chosen:
                kept = [r for r in runs if os.path.isdir(os.path.join(r.run_dir, "trajectories"))]
                why = ("" if kept else
                       f": none of its {len(runs)} run directories has a trajectories/ folder (not kept with "
                       f"them), so Fig. 3 cannot be rebuilt from these directories")
                notes.append(f"Fig. 3 ({'a' if before else 'b'}): {algorithm} has no kept trajectories "
                             f"{'before' if before else 'after'} the malfunction{why}")
            else:
                where = ", ".join(f"seed {s} round {r} (episode {e})" for s, r, e in rounds)
                notes.append(f"Fig. 3 ({'a' if before else 'b'}) {algorithm}: {where}")
        ax.set_title(f"({'a' if before else 'b'}) {'before' if before else 'after'} the malfunction", fontsize=10)
        ax.set_xlabel("x (m)")
        if panel == 0:
            ax.set_ylabel("y (m)")
        ax.grid(alpha=0.3)
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=8, loc="best")
        else:
            ax.text(0.5, 0.5, "no kept trajectories", transform=ax.transAxes, ha="center", color="dimgray")
    if xs_all:  # one scale for both panels, so that distances compare
        pad = 0.05 * max(max(xs_all) - min(xs_all), max(ys_all) - min(ys_all), 0.2)
        for ax in axes:
            ax.set_xlim(min(xs_all) - pad, max(xs_all) + pad)
            ax.set_ylim(min(ys_all) - pad, max(ys_all) + pad)
            ax.set_aspect("equal", adjustable="box")
    fig.suptitle("Fig. 3: x-y trajectories of greedy episodes", fontsize=11)
    fig.tight_layout()
    fig.savefig(png_path, dpi=130)
    plt.close(fig)
