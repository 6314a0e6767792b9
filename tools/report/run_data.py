"""One run directory as the report reads it: the resolved config (algorithm, seed, malfunction episode),
eval.csv's rows and the kept greedy trajectories. A run directory is what rqf-launch / rqf-train leave
(run_id, config.textproto, eval.csv, trajectories/round_<id>.csv); anything else is refused."""

import csv
import os
import re

import textproto

RUN_ID_FILE = "run_id"
CONFIG_FILE = "config.textproto"
EVAL_FILE = "eval.csv"
EVAL_MISSED_FILE = "eval_missed.csv"  # the rounds the learner could not run, with the reason (may be absent)
LEARNER_LOG = "learner.log"
LEARNER_CSV = "learner.csv"
DEFAULT_AGENTS = 4  # the multi-agent Ant "4x2", the one task a config describes: one agent per leg
COMPLETE_LINE = "the run is complete"  # the learner's log line at the end of a finished run

EVAL_COLUMNS = ("round", "global_episode", "version", "episodes", "mean_return", "ci95", "stddev",
                "stable_fraction", "mean_length", "final_test", "phase")


class RunDirError(ValueError):
    """The directory is not a run directory, or its files are malformed."""


class NotARunDirError(RunDirError):
    """The path exists but is not a run directory (no run_id or config.textproto, or not a directory at all):
    what a glob such as exp/* also matches (rqf-experiment's logs/, a report folder)."""


class EvalRound:
    __slots__ = ("round", "global_episode", "episodes", "mean_return", "ci95", "stable_fraction", "final_test",
                 "phase")

    def __init__(self, row):
        self.round = int(row["round"])
        self.global_episode = int(row["global_episode"])
        self.episodes = int(row["episodes"])
        self.mean_return = float(row["mean_return"])
        self.ci95 = float(row["ci95"])  # half width of the mean return's 95% interval
        self.stable_fraction = float(row["stable_fraction"])
        self.final_test = int(row["final_test"]) == 1
        self.phase = int(row["phase"])


def is_complete(run_dir):
    """True when the learner logged the end of the run (rqf-launch's "completed")."""
    log = os.path.join(run_dir, LEARNER_LOG)
    if not os.path.isfile(log):
        return False
    with open(log, encoding="utf-8", errors="replace") as f:
        return any(COMPLETE_LINE in line for line in f)


def agent_count(run_dir):
    """(number of agents, where it was read): the c_j columns of learner.csv's header, one per agent (the team
    weights every learner logs, IQF included); else DEFAULT_AGENTS, the Ant 4x2 that the config does not name."""
    path = os.path.join(run_dir, LEARNER_CSV)
    if os.path.isfile(path):
        with open(path, newline="", encoding="utf-8", errors="replace") as f:
            header = next(csv.reader(f), [])
        agents = sum(1 for column in header if re.fullmatch(r"c_[0-9]+", column))
        if agents > 0:
            return agents, "learner.csv's c_j columns"
    return DEFAULT_AGENTS, "no learner.csv with c_j columns: the Ant 4x2's, by default"


def scheduled_malfunctions(config):
    """[(episode, malfunction message)] of the schedule's events with a malfunction that is active, in order."""
    schedule = config.first("schedule")
    if not isinstance(schedule, textproto.Message):
        return []
    found = []
    for event in schedule.get("event", []):
        malfunction = event.first("malfunction")
        if isinstance(malfunction, textproto.Message) and malfunction.first("active", True):
            found.append((int(event.first("at_episode", 0)), malfunction))
    return found


def malfunction_episodes(config):
    """Episodes at which the schedule breaks a leg (events with a malfunction that is active)."""
    return sorted(episode for episode, _ in scheduled_malfunctions(config))


def read_csv_rows(run_dir, name):
    """The rows of <run_dir>/<name> as dicts; RunDirError naming the file when it is missing."""
    path = os.path.join(run_dir, name)
    if not os.path.isfile(path):
        raise RunDirError(f"{run_dir}: no {name}")
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


class RunData:
    def __init__(self, run_dir):
        self.run_dir = os.path.abspath(run_dir)
        if not os.path.exists(self.run_dir):
            raise RunDirError(f"{run_dir}: no such directory")
        if not os.path.isdir(self.run_dir):
            raise NotARunDirError(f"{run_dir} is not a run directory (it is not a directory)")
        missing = [f for f in (RUN_ID_FILE, CONFIG_FILE) if not os.path.isfile(os.path.join(self.run_dir, f))]
        if missing:
            hint = ""
            if os.path.isdir(self.run_dir):
                inner = sorted(d for d in os.listdir(self.run_dir)
                               if os.path.isfile(os.path.join(self.run_dir, d, RUN_ID_FILE)))
                if inner:
                    shown = ", ".join(inner[:6]) + (", ..." if len(inner) > 6 else "")
                    hint = f"; it holds run directories ({shown}): pass those"
            raise NotARunDirError(f"{run_dir} is not a run directory (it has no {' and no '.join(missing)}; "
                              f"a run directory is what rqf-launch --run-dir DIR leaves){hint}")
        with open(os.path.join(self.run_dir, RUN_ID_FILE), encoding="utf-8") as f:
            self.run_id = f.read().strip()
        try:
            self.config = textproto.parse_file(os.path.join(self.run_dir, CONFIG_FILE))
        except textproto.TextprotoError as e:
            raise RunDirError(f"{run_dir}/{CONFIG_FILE}: {e}") from e
        self.algorithm = str(self.config.path("learner.algorithm", "RQF"))  # the schema's default
        self.seed = int(self.config.path("run.seed", 0))
        self.total_episodes = int(self.config.first("total_training_episodes", 0))
        self.final_test_episodes = int(self.config.path("evaluation.final_test_episodes", 0))
        self.malfunctions = malfunction_episodes(self.config)
        self.every_episodes = int(self.config.path("evaluation.every_episodes", 100))  # the schema's default
        self.rounds = self._read_eval()
        self.missed = self._read_missed()
        self.agents, self.agents_source = agent_count(self.run_dir)
        # A run directory of CSVs alone (docs/results/) has no learner.log: there the end-of-training final test
        # in eval.csv says that the run reached its end.
        self.complete = is_complete(self.run_dir) or (
            not os.path.isfile(os.path.join(self.run_dir, LEARNER_LOG)) and self.final_test_episodes > 0
            and any(r.final_test and r.global_episode >= self.total_episodes for r in self.rounds))

    def _read_eval(self):
        path = os.path.join(self.run_dir, EVAL_FILE)
        if not os.path.isfile(path):
            return []  # a run stopped before its first round: stated as missing data, not an error
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            absent = [c for c in EVAL_COLUMNS if c not in (reader.fieldnames or [])]
            if absent:
                raise RunDirError(f"{path}: missing columns {', '.join(absent)}")
            try:
                return [EvalRound(row) for row in reader]
            except (TypeError, ValueError) as e:
                raise RunDirError(f"{path}: malformed row: {e}") from e

    def _read_missed(self):
        """{global_episode: reason} of eval_missed.csv (empty without the file)."""
        path = os.path.join(self.run_dir, EVAL_MISSED_FILE)
        if not os.path.isfile(path):
            return {}
        with open(path, newline="", encoding="utf-8") as f:
            try:
                return {int(row["global_episode"]): row.get("reason", "") for row in csv.DictReader(f)}
            except (KeyError, TypeError, ValueError) as e:
                raise RunDirError(f"{path}: malformed row: {e}") from e

    def missing_periodic_rounds(self):
        """The training episodes at which a periodic round fell due and eval.csv has none: every every_episodes
        up to the end of training (the learner leaves the round due at the very end to the final test) in a
        complete run, up to its last periodic round in one still going or stopped."""
        if self.every_episodes <= 0:
            return []
        have = {r.global_episode for r in self.periodic_rounds()}
        if self.complete:
            last = self.total_episodes - (1 if self.final_test_episodes > 0 else 0)
        else:
            last = max(have, default=0)
        return [e for e in range(self.every_episodes, last + 1, self.every_episodes) if e not in have]

    @property
    def name(self):
        """<label>-seed<N>; the label is the report's group (rqf_report.run_label), else the algorithm."""
        return f"{getattr(self, 'label', None) or self.algorithm}-seed{self.seed}"

    def periodic_rounds(self):
        return [r for r in self.rounds if not r.final_test]

    def final_test(self, phase):
        """The last final-test round of a phase (0 = before the malfunction, 1 = after), or None."""
        rows = [r for r in self.rounds if r.final_test and r.phase == phase]
        return rows[-1] if rows else None

    def trajectory_round(self, before_malfunction):
        """The eval round whose trajectories Fig. 3 shows: before the malfunction, the end-of-phase-0 test
        (else the last periodic round before the malfunction episode); after it, the last round of the run
        that lies after the malfunction. For periodic rounds the episode decides, not the phase column: the
        learner writes phase 0 on every periodic round. None if no such round kept a trajectory file."""
        cut = self.malfunctions[0] if self.malfunctions else None
        if before_malfunction:
            rows = [r for r in self.periodic_rounds() if cut is None or r.global_episode < cut]
            test = self.final_test(0)
            if test is not None and cut is not None:
                rows.append(test)
        elif cut is None:
            rows = list(self.rounds)
        else:
            rows = [r for r in self.rounds
                    if (r.final_test and r.phase >= 1) or (not r.final_test and r.global_episode > cut)]
        for r in reversed(rows):
            if os.path.isfile(self.trajectory_path(r.round)):
                return r
        return None

    def trajectory_path(self, round_id):
        return os.path.join(self.run_dir, "trajectories", f"round_{round_id}.csv")

    def trajectories(self, round_id):
        """{episode: ([x...], [y...])} of the kept greedy episodes of a round, in episode order."""
        episodes = {}
        with open(self.trajectory_path(round_id), newline="", encoding="utf-8") as f:
            for row in csv.DictReader(f):
                xs, ys = episodes.setdefault(int(row["episode"]), ([], []))
                xs.append(float(row["x"]))
                ys.append(float(row["y"]))
        return dict(sorted(episodes.items()))
