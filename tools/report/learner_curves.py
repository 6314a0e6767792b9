#!/usr/bin/python3
"""rqf-learner-curves: the learner's diagnostics (learner.csv) of several runs in one figure.

  rqf-learner-curves --csv LABEL=FILE [LABEL=FILE ...] --out FILE.png [--csv-out FILE.csv]

Panels against updates: the mean predicted Q (over agents and batch), the mean |TD error|, the loss (log
scale), the maximisation gap (mean over agents of target_max_j - q_j: how far the target network's best
action at s' lies above the prediction at the replayed action; present in learner.csv files that have the
per-agent columns), the team weights c_j of the graph in force and, per agent, the mean square of the
target network's maximising action a'* (greedy_a2_j: 1/3 if a'* were uniform in the action box, 1 with every
component at a bound; in learner.csv files that have it). A vertical line marks the update at which a run's
c_j changed (the graph switch at the malfunction). Curves whose labels differ only in a trailing seed
("RQF-seed1", "RQF-seed2") are one group: one colour, a thin line per seed, one legend entry below the panels.
rqf-report draws the same figure for its runs
(learner.png); this entry point compares arbitrary learner.csv files, e.g. runs that differ in one setting.

Exit codes: 0 written; 2 bad input (a missing file, a file without learner.csv's columns, a bad LABEL=FILE);
1 anything else.
"""

import argparse
import csv
import math
import os
import re
import sys

# learner.csv columns this figure reads (learner/learner_metrics.h writes them).
REQUIRED_COLUMNS = ("updates", "loss", "mean_q", "mean_abs_td")


class LearnerCsvError(Exception):
    """A learner.csv that cannot be read as one."""


class LearnerCurve:
    """One run's learner.csv: columns as lists of floats, one entry per logged row."""

    def __init__(self, label, path):
        self.label = label
        self.path = path
        try:
            with open(path, newline="", encoding="utf-8") as f:
                rows = list(csv.DictReader(f))
        except OSError as e:
            raise LearnerCsvError(f"{path}: {e.strerror}") from e
        if not rows:
            raise LearnerCsvError(f"{path}: no rows")
        missing = [c for c in REQUIRED_COLUMNS if c not in rows[0]]
        if missing:
            raise LearnerCsvError(f"{path}: not a learner.csv: no column {', '.join(missing)}")
        self.team_weight_columns = sorted((c for c in rows[0] if c.startswith("c_")), key=lambda c: int(c[2:]))
        agents = [c[2:] for c in self.team_weight_columns]
        per_agent = tuple(f"{kind}_{j}" for kind in ("q", "target_max") for j in agents)
        self.has_per_agent = bool(agents) and all(c in rows[0] for c in per_agent)
        greedy = tuple(f"greedy_a2_{j}" for j in agents)
        self.has_greedy = bool(agents) and all(c in rows[0] for c in greedy)
        optional = (per_agent if self.has_per_agent else ()) + (greedy if self.has_greedy else ())
        self.columns = {}
        for name in REQUIRED_COLUMNS + tuple(self.team_weight_columns) + optional:
            values = []
            for line, row in enumerate(rows, start=2):
                if row[name] == "" and name in optional:  # a row written before the first update
                    values.append(float("nan"))
                    continue
                try:
                    values.append(float(row[name]))
                except (TypeError, ValueError) as e:
                    raise LearnerCsvError(f"{path}:{line}: column {name}: {row[name]!r} is not a number") from e
            self.columns[name] = values

    @property
    def updates(self):
        return self.columns["updates"]

    def maximisation_gap(self):
        """Per row, the mean over agents of target_max_j - q_j; None without the per-agent columns."""
        if not self.has_per_agent:
            return None
        agents = [c[2:] for c in self.team_weight_columns]
        return [sum(self.columns[f"target_max_{j}"][k] - self.columns[f"q_{j}"][k] for j in agents) / len(agents)
                for k in range(len(self.updates))]

    def greedy_square(self):
        """{agent: per row greedy_a2_agent}; None without the greedy_a2_j columns."""
        if not self.has_greedy:
            return None
        return {c[2:]: self.columns[f"greedy_a2_{c[2:]}"] for c in self.team_weight_columns}

    def graph_switches(self):
        """Updates at which the team weights c_j differ from the previous row's."""
        weights = list(zip(*(self.columns[c] for c in self.team_weight_columns)))
        return [self.updates[k] for k in range(1, len(weights)) if weights[k] != weights[k - 1]]

    def first_update_above(self, column, threshold):
        """The first logged update at which `column` exceeds `threshold` (None if never): where a run diverges."""
        for u, v in zip(self.updates, self.columns[column]):
            if not math.isfinite(v) or v > threshold:
                return u
        return None


def curve_group(label):
    """The group of a curve labelled `label`: the label without a trailing seed ("RQF-seed2" -> "RQF")."""
    match = re.match(r"^(.*?)[-_ ]?seed\d+$", label)
    return match.group(1) if match and match.group(1) else label


def group_colours(groups):
    """{group: colour}, one colour per group in first-seen order: matplotlib's 10 cycle colours, then tab20's."""
    import matplotlib

    palette = [f"C{k}" for k in range(10)]
    if len(groups) > len(palette):
        tab20 = matplotlib.colormaps["tab20"]
        palette = [tab20(k / 20) for k in range(20)]
    return {g: palette[k % len(palette)] for k, g in enumerate(groups)}


def plain_ticks(ax, scale):
    """Tick labels as plain numbers ("2", "4", "0.5", "1e+04"), never "1.37978x10^0" or "4x10^0"."""
    from matplotlib.ticker import FuncFormatter, NullFormatter

    plain = FuncFormatter(lambda v, _: f"{v:.3g}")
    ax.yaxis.set_major_formatter(plain)
    if scale in ("log", "symlog"):
        low, high = ax.get_ylim()
        # Within about a decade a log axis has one major tick or none: label its minor ticks (2, 3, 4, ...).
        narrow = scale == "log" and low > 0 and high / low < 12
        ax.yaxis.set_minor_formatter(plain if narrow else NullFormatter())


def write_learner_curves(curves, png_path, csv_path=None):
    """One figure, six panels. Curves are grouped by their label without the seed (curve_group): one colour per
    group, each curve (seed) a thin line of it; the legend, below the panels, names the groups, not the curves.
    csv_path, if given, gets the summary per curve."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    groups = []
    for curve in curves:
        if curve_group(curve.label) not in groups:
            groups.append(curve_group(curve.label))
    colours = group_colours(groups)
    many = len(curves) > len(groups)  # several seeds per group: thinner lines
    lw = 0.7 if many else 1.0
    agent_styles = ("-", "--", ":", "-.")

    fig, axes = plt.subplots(3, 2, figsize=(11, 10), sharex=True)
    panels = ((axes[0][0], "mean_q", "mean predicted Q (per agent)", "symlog"),
              (axes[0][1], "mean_abs_td", "mean |TD error|", "log"),
              (axes[1][0], "loss", "loss", "log"),
              (axes[1][1], "gap", "maximisation gap: mean_j (target_max_j - q_j)", "symlog"),
              (axes[2][0], None, "team weights c_j (line style: agent j)", "linear"),
              (axes[2][1], "greedy", "greedy action: mean a'*² per agent (style: agent; dotted grey: uniform)",
               "linear"))
    axes[2][1].axhline(1 / 3, color="grey", lw=0.8, ls=":")
    largest = {}  # panel column -> largest |value| drawn (symlog only where it spans more than its linear part)
    for curve in curves:
        color = colours[curve_group(curve.label)]
        for ax, column, _, _ in panels:
            if column == "gap":
                gap = curve.maximisation_gap()
                if gap is not None:
                    ax.plot(curve.updates, gap, color=color, lw=lw)
                    largest["gap"] = max([largest.get("gap", 0)] + [abs(g) for g in gap if math.isfinite(g)])
            elif column == "greedy":
                for m, (agent, values) in enumerate((curve.greedy_square() or {}).items()):
                    ax.plot(curve.updates, values, color=color, lw=lw, ls=agent_styles[m % 4])
            elif column is None:
                for m, c in enumerate(curve.team_weight_columns):
                    ax.plot(curve.updates, curve.columns[c], color=color, lw=lw, ls=agent_styles[m % 4])
            else:
                positive = column != "mean_q"
                ys = [v if (not positive or v > 0) else float("nan") for v in curve.columns[column]]
                ax.plot(curve.updates, ys, color=color, lw=lw)
                largest[column] = max([largest.get(column, 0)] + [abs(v) for v in ys if math.isfinite(v)])
            for u in curve.graph_switches():
                ax.axvline(u, color=color, ls="--", lw=0.6, alpha=0.6)
    for ax, column, title, scale in panels:
        ax.set_title(title, fontsize=9)
        if scale == "symlog" and largest.get(column, 0) <= 10:
            scale = "linear"  # all within symlog's linear part: a linear axis, with ticks
        if scale == "symlog":
            ax.set_yscale("symlog", linthresh=10)
        else:
            ax.set_yscale(scale)
        plain_ticks(ax, scale)
        ax.grid(alpha=0.3)
    axes[2][1].set_ylim(0, 1.05)
    for ax in (axes[2][0], axes[2][1]):
        ax.set_xlabel("updates")
        ax.xaxis.set_tick_params(labelbottom=True)
    handles = [Line2D([], [], color=colours[g], lw=2) for g in groups]
    labels = [g + (f" ({sum(curve_group(c.label) == g for c in curves)} runs)" if many else "") for g in groups]
    agents = max((len(c.team_weight_columns) for c in curves), default=0)
    for m in range(min(agents, 4)):
        handles.append(Line2D([], [], color="grey", lw=1, ls=agent_styles[m]))
        labels.append(f"agent {m}" + (f", {m + 4}, ..." if agents > 4 and m + 4 < agents else ""))
    fig.legend(handles, labels, loc="lower center", ncol=min(len(handles), 6), fontsize=8, frameon=False)
    note = "thin lines: one run each; " if many else ""
    fig.suptitle(f"Learner diagnostics (learner.csv); colour: setting; {note}dashed verticals: graph switch",
                 fontsize=10)
    rows = (len(handles) + 5) // 6
    fig.tight_layout(rect=(0, 0.025 * rows + 0.01, 1, 1))
    fig.savefig(png_path, dpi=120)
    plt.close(fig)

    if csv_path:
        with open(csv_path, "w", newline="", encoding="utf-8") as f:
            w = csv.writer(f)
            w.writerow(["label", "file", "last_update", "last_mean_q", "max_mean_q", "max_loss",
                        "first_update_loss_above_1e4", "max_maximisation_gap"])
            for curve in curves:
                diverged = curve.first_update_above("loss", 1e4)
                gap = curve.maximisation_gap()
                gap = None if gap is None else [g for g in gap if math.isfinite(g)] or None
                w.writerow([curve.label, curve.path, int(curve.updates[-1]), f"{curve.columns['mean_q'][-1]:.6g}",
                            f"{max(curve.columns['mean_q']):.6g}", f"{max(curve.columns['loss']):.6g}",
                            "" if diverged is None else int(diverged), "" if gap is None else f"{max(gap):.6g}"])


def parse_labelled(values, flag="--csv", what="FILE"):
    """[(label, path)] from LABEL=PATH arguments; LearnerCsvError names the flag of a malformed one."""
    pairs = []
    for v in values:
        label, sep, path = v.rpartition("=")  # a label may hold "=", a path rarely does
        if not sep or not label or not path:
            raise LearnerCsvError(f"{flag} {v!r}: expected LABEL={what}")
        pairs.append((label, path))
    return pairs


def main(argv=None):
    parser = argparse.ArgumentParser(prog="rqf-learner-curves", description=__doc__.split("\n\n")[0])
    parser.add_argument("--csv", nargs="+", required=True, metavar="LABEL=FILE", help="learner.csv files")
    parser.add_argument("--out", required=True, metavar="FILE.png", help="the figure")
    parser.add_argument("--csv-out", metavar="FILE.csv", help="a summary row per curve (where it diverged)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    try:
        curves = [LearnerCurve(label, path) for label, path in parse_labelled(args.csv)]
    except LearnerCsvError as e:
        print(f"rqf-learner-curves: {e}", file=sys.stderr)
        return 2
    write_learner_curves(curves, args.out, args.csv_out)
    print(f"rqf-learner-curves: wrote {os.path.abspath(args.out)}"
          + (f" and {os.path.abspath(args.csv_out)}" if args.csv_out else ""))
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as e:  # a runtime failure: exit 1, with the cause
        print(f"rqf-learner-curves: failed: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(1)
