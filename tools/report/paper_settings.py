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
    return notes
