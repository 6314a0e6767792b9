"""What the runner does with one run directory: start it, resume it, or skip it -- and how far it is.

  no directory, or one without run_id   -> start (rqf-launch --config ... --run-dir DIR)
  run_id, learner.log says complete     -> skip
  run_id, not complete                  -> resume (rqf-launch --resume --run-dir DIR), after checking that
                                           the directory holds this cell's algorithm and seed
"""

import os

import textproto  # tools/report/textproto.py (the runner puts tools/report on sys.path)
from run_data import is_complete  # tools/report/run_data.py: learner.log says "the run is complete"

START, RESUME, SKIP = "start", "resume", "skip"


class RunStateError(ValueError):
    pass


def _override(sets, field):
    value = None
    for s in sets:
        key, _, v = s.partition("=")
        if key.strip() == field:
            value = v.strip()
    return value


def expected_run(plan):
    """(algorithm, total training episodes) the cell's run will have: its config file with its --sets."""
    try:
        config = textproto.parse_file(plan.config_path)
    except (OSError, textproto.TextprotoError) as e:
        raise RunStateError(f"{plan.config_path}: {e}") from e
    algorithm = _override(plan.sets, "learner.algorithm") or config.path("learner.algorithm", "RQF")
    total = _override(plan.sets, "total_training_episodes") or config.first("total_training_episodes", 0)
    try:
        return str(algorithm), int(total)
    except ValueError as e:
        raise RunStateError(f"{plan.name}: total_training_episodes {total!r} is not a number") from e


def decide(plan):
    """START, RESUME or SKIP for the cell's directory; RunStateError if it holds another run."""
    if not os.path.isfile(os.path.join(plan.run_dir, "run_id")):
        return START
    config_path = os.path.join(plan.run_dir, "config.textproto")
    try:
        config = textproto.parse_file(config_path)
    except (OSError, textproto.TextprotoError) as e:
        raise RunStateError(f"{plan.run_dir} has a run_id but no readable config.textproto: {e}") from e
    algorithm, _ = expected_run(plan)
    found = (str(config.path("learner.algorithm", "RQF")), int(config.path("run.seed", 0)))
    if found != (algorithm, plan.seed):
        raise RunStateError(f"{plan.run_dir} holds a {found[0]} run of seed {found[1]}, not {algorithm} seed "
                            f"{plan.seed}: move it away or choose another --root")
    return SKIP if is_complete(plan.run_dir) else RESUME


def episodes_done(run_dir):
    """The global episode of train.csv's last row (0 when there is none yet)."""
    path = os.path.join(run_dir, "train.csv")
    try:
        with open(path, "rb") as f:
            f.seek(0, os.SEEK_END)
            size = f.tell()
            f.seek(max(0, size - 4096))
            data = f.read().decode("utf-8", "replace")
    except OSError:
        return 0
    lines = data.splitlines()
    if not data.endswith("\n"):
        lines = lines[:-1]  # a row still being written
    for line in reversed(lines):
        head = line.split(",", 1)[0]
        if head.isdigit():
            return int(head)
    return 0
