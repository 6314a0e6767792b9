"""The paper's "team reward" read two ways (FACTS.md §11: both checked against the reference code; neither is
proven), for every table that puts our returns beside the paper's Table I:

  reading (a): the team scalar per episode -- the one reward of each env step, which every agent receives,
               summed over the episode's steps: what eval.csv's mean_return holds (a flip counts -100 once);
  reading (b): the same summed over the agents as well, (number of agents) x (a): in MaMuJoCo every agent
               receives the team reward, and the authors' Mixed Q-Functionals code trains on R_total = sum_i r_i.
               A flip then counts -100 per agent (-400 with four), which the product already holds since (a)
               holds one -100.

Each seed's return is scaled by its own run's number of agents (RunData.agents: learner.csv's c_j columns, else
4), so a mean over seeds, its 95% interval and a paired difference scale by the same factor. The stable fraction
is the same in both readings."""

from run_data import DEFAULT_AGENTS

READINGS = ("a", "b")


def agents_of(run):
    return getattr(run, "agents", DEFAULT_AGENTS)


def team_return(run, mean_return, reading):
    """One run's return in a reading: (a) as eval.csv holds it, (b) times the run's number of agents."""
    if reading == "a":
        return mean_return
    if reading == "b":
        return agents_of(run) * mean_return
    raise ValueError(f"no reading {reading!r} (readings: {', '.join(READINGS)})")


def group_agents(runs):
    """The number of agents the runs share, or None when they differ."""
    counts = {agents_of(r) for r in runs}
    return counts.pop() if len(counts) == 1 else None


def reading_label(reading, agents=DEFAULT_AGENTS):
    """'reading (a): the team scalar per episode' / 'reading (b): summed over the 4 agents (×4)'; agents None: the
    runs differ in it."""
    if reading == "a":
        return "reading (a): the team scalar per episode"
    if agents is None:
        return "reading (b): summed over each run's agents"
    return f"reading (b): summed over the {agents} agents (×{agents})"


def agents_statement(groups):
    """Where reading (b)'s factor comes from, per group, in one sentence."""
    parts = []
    for label, runs in groups.items():
        sources = sorted({getattr(r, "agents_source", "the default") for r in runs})
        counts = sorted({agents_of(r) for r in runs})
        parts.append(f"{label} {' or '.join(map(str, counts))} ({'; '.join(sources)})")
    return ("Reading (b)'s number of agents, per group: " + ", ".join(parts) + "." if parts else
            f"Reading (b)'s number of agents: {DEFAULT_AGENTS} (the Ant 4x2).")


def inside_interval(mean, paper):
    """True iff mean lies in the paper's 95% interval, paper = (its mean, its half-width)."""
    return paper[0] - paper[1] <= mean <= paper[0] + paper[1]


def readings_inside(means, paper):
    """Which readings put our mean inside the paper's 95% interval, in words; means: {reading: mean or None}."""
    known = {k: m for k, m in means.items() if m is not None}
    if not known:
        return "no data"
    inside = [k for k in READINGS if k in known and inside_interval(known[k], paper)]
    if not inside:
        return "neither reading"
    if len(inside) == len(READINGS):
        return "both readings"
    return " and ".join(f"reading ({k})" for k in inside) + " only"
