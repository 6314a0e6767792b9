"""An experiment: the grid algorithm x seed of rqf-launch runs, from a schedule name, a spec file and flags.

Spec file (optional; `key = value` lines, # comments; the command line's flags win over it):

    schedule = scaled                          # paper | scaled | stable | strong | paper-strong: the configs
    seeds = 1 2 3
    root = runs/scaled
    parallel = 1
    config RQF = configs/scaled-rqf.textproto  # replaces (or adds) one algorithm's config
    set = evaluation.episodes_per_round=20     # a --set for every run (repeatable)

Each run is <root>/<algo>-seed<k> (algo in lower case), started with --set run.seed=k plus the sets.
"""

import os
import re

SCHEDULES = {
    # The paper's schedule: 60,000 episodes, malfunction at 30,000, evaluation every 100 episodes.
    "paper": {"IQF": "configs/paper-iqf.textproto", "RQF": "configs/paper-rqf.textproto"},
    # Scaled so that one run finishes within 30 minutes on the 2-core machine (see the configs' headers).
    "scaled": {"IQF": "configs/scaled-iqf.textproto", "RQF": "configs/scaled-rqf.textproto"},
    # The scaled schedule with the stabilised learner settings chosen by the screening ablation, the same for
    # every algorithm (docs/RESULTS.md): IQF, RQF, SUM (VDN, the control without the graph) and RQF with the
    # broken agent's weight at 0 after the malfunction (RQF_C0).
    "stable": {"IQF": "configs/stable-iqf.textproto", "RQF": "configs/stable-rqf.textproto",
               "SUM": "configs/stable-sum.textproto", "RQF_C0": "configs/stable-rqf-c0.textproto"},
    # The scaled schedule with the learner the learning-strength screening chose (Huber delta 10, 3-step returns;
    # docs/RESULTS.md, "Learning strength"), the same for IQF, RQF and SUM.
    "strong": {"IQF": "configs/strong-iqf.textproto", "RQF": "configs/strong-rqf.textproto",
               "SUM": "configs/strong-sum.textproto"},
    # The paper's schedule with the strong learner and evaluation rounds of 20 episodes (the configs' headers).
    "paper-strong": {"IQF": "configs/paper-strong-iqf.textproto", "RQF": "configs/paper-strong-rqf.textproto"},
}

_ALGO = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


class SpecError(ValueError):
    pass


class RunPlan:
    """One cell of the grid."""

    def __init__(self, index, algorithm, seed, config_path, sets, root):
        self.index = index            # position in the grid: fixes the run's DDS domain
        self.algorithm = algorithm    # the grid's name for it (IQF, RQF, ...)
        self.seed = seed
        self.config_path = config_path
        self.sets = [f"run.seed={seed}"] + list(sets)
        self.run_dir = os.path.join(root, f"{algorithm.lower()}-seed{seed}")

    @property
    def name(self):
        return f"{self.algorithm.lower()}-seed{self.seed}"


def read_spec_file(path):
    """{'schedule': str, 'seeds': [int], 'root': str, 'parallel': int, 'configs': {algo: path}, 'sets': [str]}
    with only the keys the file gives; relative config paths are relative to the spec file."""
    spec = {}
    base = os.path.dirname(os.path.abspath(path))
    try:
        with open(path, encoding="utf-8") as f:
            lines = f.readlines()
    except OSError as e:
        raise SpecError(f"{path}: {e.strerror}") from e
    for number, raw in enumerate(lines, 1):
        line = raw.split("#", 1)[0].strip()
        if not line:
            continue
        if "=" not in line:
            raise SpecError(f"{path}:{number}: expected 'key = value', got {raw.strip()!r}")
        key, value = (part.strip() for part in line.split("=", 1))
        words = key.split()
        try:
            if key == "schedule":
                spec["schedule"] = value
            elif key == "seeds":
                spec["seeds"] = [int(s) for s in value.replace(",", " ").split()]
            elif key == "root":
                spec["root"] = value if os.path.isabs(value) else os.path.join(base, value)
            elif key == "parallel":
                spec["parallel"] = int(value)
            elif key == "set":
                spec.setdefault("sets", []).append(value)
            elif len(words) == 2 and words[0] == "config":
                path_value = value if os.path.isabs(value) else os.path.join(base, value)
                spec.setdefault("configs", {})[words[1]] = path_value
            else:
                raise SpecError(f"{path}:{number}: unknown key {key!r} (schedule, seeds, root, parallel, "
                                "config ALGO, set)")
        except ValueError as e:
            if isinstance(e, SpecError):
                raise
            raise SpecError(f"{path}:{number}: bad value {value!r} for {key}") from e
    return spec


def build_grid(schedule, configs, seeds, sets, root, source_dir):
    """[RunPlan] of the grid, algorithms in the order IQF, RQF, SUM, then others; seeds in the given order."""
    if schedule is not None and schedule not in SCHEDULES:
        raise SpecError(f"unknown schedule {schedule!r} ({', '.join(sorted(SCHEDULES))})")
    chosen = {a: os.path.join(source_dir, p) for a, p in SCHEDULES.get(schedule, {}).items()}
    chosen.update(configs)
    if not chosen:
        raise SpecError(f"no configs: give --schedule {'|'.join(sorted(SCHEDULES))} or --config ALGO=FILE")
    for algorithm, path in chosen.items():
        if not _ALGO.match(algorithm):
            raise SpecError(f"algorithm name {algorithm!r}: letters, digits and _ only")
        if not os.path.isfile(path):
            raise SpecError(f"config of {algorithm}: {path}: no such file")
    if not seeds:
        raise SpecError("no seeds")
    if len(set(seeds)) != len(seeds):
        raise SpecError(f"seeds repeat: {seeds}")
    for s in sets:
        if "=" not in s:
            raise SpecError(f"--set {s!r}: expected FIELD=VALUE")
        if s.split("=", 1)[0].strip() == "run.seed":
            raise SpecError("--set run.seed: the grid sets the seed of each run")
    order = sorted(chosen, key=lambda a: ({"IQF": 0, "RQF": 1, "SUM": 2}.get(a, 3), a))
    plans = []
    for algorithm in order:
        for seed in seeds:
            plans.append(RunPlan(len(plans), algorithm, seed, os.path.abspath(chosen[algorithm]), sets, root))
    names = [p.name for p in plans]
    if len(set(names)) != len(names):
        raise SpecError("two algorithms have the same name in lower case")
    return plans
