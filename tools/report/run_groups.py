"""How rqf-report groups runs: by label (given, or the rqf-experiment grid name of the run directory, or the
algorithm), in the paper's order (IQF, RQF), then its control (SUM), then the rest."""

import os
import re

from run_data import RunDirError

_GRID_DIR = re.compile(r"^(?P<name>[A-Za-z0-9_]+)-seed\d+$")


def run_label(run, given=None):
    """The group a run is reported in: the given label, else its rqf-experiment grid name where that is not its
    algorithm's, else its algorithm."""
    if given:
        return given
    match = _GRID_DIR.match(os.path.basename(run.run_dir))
    if match and match.group("name").upper() != run.algorithm:
        return match.group("name").upper()
    return run.algorithm


def group_runs(runs):
    """label -> [RunData] (each run's .label, else its algorithm), IQF, RQF, SUM first (the paper's order, then
    its control), others after; the same label and seed twice is an error."""
    groups = {}
    for run in runs:
        label = getattr(run, "label", None) or run.algorithm
        same = [r for r in groups.get(label, []) if r.seed == run.seed]
        if same:
            raise RunDirError(f"{run.run_dir} and {same[0].run_dir} are both {label} seed {run.seed}")
        groups.setdefault(label, []).append(run)
    order = sorted(groups, key=lambda a: ({"IQF": 0, "RQF": 1, "SUM": 2}.get(a, 3), a))
    return {a: sorted(groups[a], key=lambda r: r.seed) for a in order}
