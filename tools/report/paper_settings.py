"""The paper's learner hyperparameters, and the notes rqf-report writes where runs differ from them, so that a
row labelled "RQF" of a variant (say, another gamma) does not pass for the paper's setting.

Values: the paper's experiment section as /work/shared/FACTS.md records it ("Hyperparameters (paper)"). Keys are
dotted paths into a run's config.textproto (idl/config.proto); a field absent from a config has the schema's
default, which is the paper's value."""

PAPER_LEARNER = {
    "learner.gamma": 0.99,
    "learner.tau": 0.01,
    "learner.learning_rate": 1e-4,
    "learner.batch_size": 512,
    "learner.env_steps_per_update": 10,
}


# The stabilisers (idl/config.proto: none is in the paper; the schema's defaults are the paper's rule), with the
# field that qualifies each when it is on.
PAPER_STABILISERS = {
    "learner.loss": ("SQUARED", {"HUBER": "learner.huber_delta"}),
    "learner.target": ("MAX", {"TOP_FRACTION_MEAN": "learner.top_fraction"}),
    "learner.max_gradient_norm": (0, {}),
    "learner.reward_clip": (0, {}),
    "exploration.epsilon_schedule": ("LINEAR", {"INVERSE_POWER": "exploration.inverse_power"}),
    "network.inverse_norm_scaling": (False, {}),
    "action_maximizer.random_search.num_samples": (1000, {}),
}
QUALIFIER_DEFAULTS = {"learner.huber_delta": 1.0, "learner.top_fraction": 0.01, "exploration.inverse_power": 5}


def _same(value, paper):
    if isinstance(paper, bool):
        return str(value).lower() == str(paper).lower()
    if isinstance(paper, (int, float)):
        try:
            return float(value) == float(paper)
        except (TypeError, ValueError):
            return False
    return str(value) == str(paper)


def departures(config):
    """["field = value", ...]: every learner hyperparameter and stabiliser of a parsed config that is not the
    paper's, in a fixed order (a stabiliser with its qualifying field, e.g. "learner.loss = HUBER (delta 1)")."""
    found = []
    for field, paper in PAPER_LEARNER.items():
        value = config.path(field, paper)
        if not _same(value, paper):
            found.append(f"{field} = {value}")
    for field, (paper, qualifiers) in PAPER_STABILISERS.items():
        value = config.path(field, paper)
        if _same(value, paper):
            continue
        text = f"{field} = {value}"
        qualifier = qualifiers.get(str(value))
        if qualifier:
            text += f" ({qualifier.rsplit('.', 1)[1]} {config.path(qualifier, QUALIFIER_DEFAULTS[qualifier])})"
        found.append(text)
    return found


def paper_setting_notes(algorithm, runs):
    """Notes on the learner hyperparameters in which an algorithm's runs (objects with .name and a parsed
    .config) differ from PAPER_LEARNER: one line per field, naming the runs unless all of them share the
    value."""
    notes = []
    for field, paper in PAPER_LEARNER.items():
        values = {run.name: run.config.path(field, paper) for run in runs}
        differing = {name: v for name, v in values.items() if float(v) != float(paper)}
        if not differing:
            continue
        if len(differing) == len(runs) and len(set(differing.values())) == 1:
            notes.append(f"{algorithm}: {field} = {next(iter(differing.values()))} in every run "
                         f"(the paper's: {paper})")
        else:
            notes.extend(f"{name}: {field} = {v} (the paper's: {paper})" for name, v in differing.items())
    stabilisers = {run.name: [d for d in departures(run.config) if d.split(" = ")[0] in PAPER_STABILISERS]
                   for run in runs}
    shared = {tuple(v) for v in stabilisers.values()}
    if len(shared) == 1 and next(iter(shared)):
        notes.append(f"{algorithm}: not the paper's method in every run: {'; '.join(next(iter(shared)))}")
    elif len(shared) > 1:
        notes.extend(f"{name}: not the paper's method: {'; '.join(v)}" for name, v in stabilisers.items() if v)
    return notes
