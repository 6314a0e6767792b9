#!/usr/bin/python3
"""rqf-report: from run directories to the paper's Fig. 2, Fig. 3 and Table I.

  rqf-report --runs [LABEL=]DIR [[LABEL=]DIR ...] [--out DIR] [--videos]

Runs are grouped by label and, within one, by seed (run.seed). A run's label is the LABEL given with it, else
the grid name of an rqf-experiment run directory (<name>-seed<N>, e.g. rqf_c0-seed2 -> RQF_C0) where that
name is not its algorithm's, else its algorithm (learner.algorithm of its config.textproto). Writes into --out
(default: <run>/report for one run; for several, report/ in the deepest directory that holds them all, e.g.
exp/report for `--runs exp/*`): fig2.png + fig2.csv (the final tests as markers at their episode),
fig3.png, table1.md + table1.csv + table1.png (our team reward in both readings of the paper's, readings.py:
(a) the team scalar per episode, (b) summed over the agents as well; the paper's numbers beside both, and which
reading puts ours inside the paper's interval; the stable fraction's interval clipped to [0, 1]),
recovery.md + recovery.csv (the episodes each run took to regain its pre-malfunction reward over 3 full eval
rounds, recovery.py; the mean's 95% interval clipped at 0), claims.md + claims.csv (the paper's claims as paired
differences over seeds: RQF - IQF and RQF - SUM in each phase's final-test reward, in both readings, and stable
fraction, claims.py),
learner.png + learner.csv (the learners' diagnostics: mean Q, |TD error|, loss, maximisation gap, c_j and
greedy-action statistics against updates, and where a run diverged), and notes.txt (missing data: unfinished
runs, fewer seeds than the paper's three, absent final tests, rounds without kept trajectories for Fig. 3;
learner hyperparameters and stabilisers other than the paper's, final tests of another length than the paper's
1,000 episodes -- also repeated in table1.md and on stdout,
as "missing data: ..." and "differs from the paper: ..." lines). A live run can be reported: the report
is of the rounds written so far, and the run is named as not complete. With --videos, also videos/<label>-before.mp4 and
-after.mp4: one greedy episode of each algorithm's best run per phase, rendered by rqf-render (videos.py).

A path among --runs that exists but is not a run directory (what `--runs exp/*` also matches: rqf-experiment's
exp/logs, a report folder, a file) is skipped with a note on stderr, as long as another path is a run.

Exit codes: 0 written; 2 bad input (no path that is a run directory, a path that does not exist, a labelled
path that is not a run directory, two runs of the same algorithm and seed, an --out that exists and is not a
directory); 1 anything else.
"""

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

from run_data import NotARunDirError, RunData, RunDirError  # noqa: E402
from run_groups import group_runs, run_label  # noqa: E402
from run_notes import missing_data_notes, protocol_notes, setting_notes  # noqa: E402


def default_out(runs):
    """<run>/report for one run; <the deepest directory holding all runs>/report for several."""
    dirs = [os.path.abspath(r.run_dir) for r in runs]
    if len(dirs) == 1:
        return os.path.join(dirs[0], "report")
    return os.path.join(os.path.commonpath(dirs), "report")


def out_problem(out):
    """Why OUT cannot be the report's directory (a file, or beneath one), or None."""
    if os.path.exists(out):
        return None if os.path.isdir(out) else "exists and is not a directory (give a directory for the report)"
    parent = os.path.dirname(os.path.abspath(out))
    while not os.path.exists(parent):
        parent = os.path.dirname(parent)
    return None if os.path.isdir(parent) else f"{parent} is not a directory, so it cannot hold the report"


def main(argv=None):
    parser = argparse.ArgumentParser(prog="rqf-report", description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", nargs="+", required=True, metavar="[LABEL=]DIR", help="run directories")
    parser.add_argument("--out", metavar="DIR",
                        help="output directory, created if absent (default: RUN/report for one run; for several, "
                             "report/ in the deepest directory holding them all, e.g. exp/report for --runs exp/*)")
    parser.add_argument("--videos", action="store_true",
                        help="also render one clip per algorithm and phase into OUT/videos (rqf-render)")
    parser.add_argument("--render-binary", default=os.path.join(HERE, "..", "render", "rqf-render"),
                        metavar="FILE", help="rqf-render, for --videos (default: the build tree's)")
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:
        return 0 if e.code == 0 else 2
    if args.out is not None:
        problem = out_problem(args.out)
        if problem:
            print(f"rqf-report: --out {args.out}: {problem}", file=sys.stderr)
            return 2
    try:
        runs, not_runs = [], []
        for value in args.runs:
            label, sep, path = value.partition("=")
            if not sep or os.path.exists(value):
                label, path = None, value
            try:
                run = RunData(path)
            except NotARunDirError as e:
                # `--runs exp/*` also matches what is not a run (rqf-experiment's exp/logs, a report folder):
                # skipped with a note where other paths are runs; alone, or labelled, it is an error.
                if label is not None:
                    raise
                not_runs.append(e)
                continue
            run.label = run_label(run, label)
            runs.append(run)
        if not runs and not_runs:
            raise not_runs[0]
        groups = group_runs(runs)
    except RunDirError as e:
        print(f"rqf-report: {e}", file=sys.stderr)
        return 2
    for e in not_runs:
        print(f"rqf-report: note: skipped {e}", file=sys.stderr)

    # Imported here so that bad input is reported without waiting for matplotlib.
    from figures import write_fig2, write_fig3
    from learner_curves import LearnerCsvError, LearnerCurve, write_learner_curves
    from claims import write_claims
    from recovery import write_recovery
    from table1 import write_table1

    if args.out is None:
        args.out = default_out(runs)
    os.makedirs(args.out, exist_ok=True)
    missing = missing_data_notes(groups)
    settings = protocol_notes(groups) + setting_notes(groups)
    notes = missing + settings
    malfunctions = sorted({ep for runs_ in groups.values() for r in runs_ for ep in r.malfunctions})
    out = lambda name: os.path.join(args.out, name)  # noqa: E731
    write_fig2(groups, malfunctions, out("fig2.csv"), out("fig2.png"), notes)
    fig3_notes = []
    write_fig3(groups, out("fig3.png"), fig3_notes)
    write_table1(groups, out("table1.md"), out("table1.csv"), out("table1.png"), notes)
    recovery_lines = write_recovery(groups, out("recovery.md"), out("recovery.csv"))
    claim_lines = write_claims(groups, out("claims.md"), out("claims.csv"))
    curves = []
    for label, runs_ in groups.items():
        for run in runs_:
            try:
                curves.append(LearnerCurve(f"{label}-seed{run.seed}", os.path.join(run.run_dir, "learner.csv")))
            except LearnerCsvError as e:
                notes.append(f"{run.name}: no learner diagnostics in learner.png ({e})")
    if curves:
        write_learner_curves(curves, out("learner.png"), out("learner.csv"))
    videos = []
    if args.videos:
        from videos import write_videos
        videos = write_videos(groups, out("videos"), args.render_binary, notes)
    with open(out("notes.txt"), "w", encoding="utf-8") as f:
        f.write("\n".join(notes + fig3_notes) + "\n")
    for algorithm, runs_ in groups.items():
        print(f"rqf-report: {algorithm}: seeds {[r.seed for r in runs_]}")
    for n in missing:
        print(f"rqf-report: missing data: {n}")
    for n in settings:
        print(f"rqf-report: differs from the paper: {n}")
    for n in fig3_notes:
        if "no kept trajectories" in n:
            print(f"rqf-report: missing data: {n}")
    for line in recovery_lines[2:-2]:
        print(f"rqf-report: recovery: {line}")
    for line in claim_lines[2:]:
        print(f"rqf-report: claim: {line}")
    print(f"rqf-report: wrote fig2.png fig2.csv fig3.png table1.md table1.csv table1.png recovery.md recovery.csv "
          f"claims.md claims.csv {'learner.png learner.csv ' if curves else ''}notes.txt to "
          f"{os.path.abspath(args.out)}")
    for path in videos:
        print(f"rqf-report: wrote {path}")
    return 0


if __name__ == "__main__":
    try:
        sys.exit(main())
    except Exception as e:  # a runtime failure (unreadable file, plotting error): exit 1, with the cause
        print(f"rqf-report: failed: {type(e).__name__}: {e}", file=sys.stderr)
        sys.exit(1)
