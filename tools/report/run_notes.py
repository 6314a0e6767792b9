"""What a report states beside its numbers: the data the runs lack against the paper's experiment (seeds, final
tests, unfinished runs, evaluation rounds missing from eval.csv), and where their protocol and settings depart from
the paper's."""

from paper_settings import paper_setting_notes
from paper_table import PAPER_RUNS, PAPER_TEST_EPISODES


def missing_data_notes(groups):
    """What the runs lack against the paper's experiment (seeds, final tests, unfinished runs). A final test
    that is there but of another length is a difference of protocol (protocol_notes), not missing data."""
    notes = []
    for algorithm, runs in groups.items():
        seeds = [r.seed for r in runs]
        if len(runs) < PAPER_RUNS:
            notes.append(f"{algorithm}: {len(runs)} seed(s) {seeds}, the paper has {PAPER_RUNS} runs"
                         + ("; no confidence interval with one seed" if len(runs) == 1 else ""))
        for run in runs:
            if not run.complete:
                last = run.rounds[-1].global_episode if run.rounds else 0
                notes.append(f"{run.name} ({run.run_dir}) is not complete: eval data up to episode {last} of "
                             f"{run.total_episodes}")
            missing = run.missing_periodic_rounds()
            if missing:
                listed = sum(1 for e in missing if e in run.missed)
                shown = ", ".join(str(e) for e in missing[:8]) + (", ..." if len(missing) > 8 else "")
                notes.append(f"{run.name}: {len(missing)} periodic evaluation round(s) missing from eval.csv (due at "
                             f"episodes {shown}); {listed} listed with the reason in eval_missed.csv")
            for phase, label in ((0, "before"), (1, "after")):
                if phase == 1 and not run.malfunctions:
                    notes.append(f"{run.name}: its schedule has no malfunction")
                    continue
                if run.final_test(phase) is None:
                    notes.append(f"{run.name}: no final test {label} the malfunction; Table I leaves it out")
        malfunction_sets = {tuple(r.malfunctions) for r in runs}
        if len(malfunction_sets) > 1:
            notes.append(f"{algorithm}: the runs break the leg at different episodes {sorted(malfunction_sets)}")
    return notes


def protocol_notes(groups):
    """Where the runs' final tests differ from the paper's protocol (their number of episodes)."""
    notes = []
    for runs in groups.values():
        for run in runs:
            for phase, label in ((0, "before"), (1, "after")):
                test = run.final_test(phase)
                if test is not None and test.episodes != PAPER_TEST_EPISODES:
                    notes.append(f"{run.name}: the final test {label} the malfunction has {test.episodes} "
                                 f"episodes (the paper: {PAPER_TEST_EPISODES})")
    return notes


def setting_notes(groups):
    """Where the runs' configs differ from the paper's settings (paper_settings.py)."""
    return [n for algorithm, runs in groups.items() for n in paper_setting_notes(algorithm, runs)]
