#!/usr/bin/env python3
"""The scaled check of learner.malfunctioned_agent_target (issue 28 item 2): per run, from its CSVs, the broken
agent's (agent 0's) target gap after the switch (target_max_0 - q_0: with MAX the max minus Q, with APPLIED the
bootstrap value used -- Q_0^target(s', 0) in the marked samples -- minus Q), its greedy a'^2, q_0 at the switch
and at the end, the largest loss before and after the switch, and the final tests.

  python3 docs/results/strong-applied/compare.py RUN_DIR... > table.md
The switch is the malfunction's episode (the schedule's first event, from config.textproto) converted to env steps
through train.csv; learner.csv rows at or after that env step count as after it."""
import csv
import re
import sys
from pathlib import Path


def rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def switch_episode(run):
    text = (run / "config.textproto").read_text()
    m = re.search(r"event\s*\{\s*at_episode:\s*(\d+)", text)
    return int(m.group(1))


def rule(run):
    return "APPLIED" if "malfunctioned_agent_target: APPLIED" in (run / "config.textproto").read_text() else "MAX"


def summarise(run):
    train, learner, evals = rows(run / "train.csv"), rows(run / "learner.csv"), rows(run / "eval.csv")
    cut = switch_episode(run)
    steps = sum(int(r["length"]) for r in train if int(r["global_episode"]) <= cut)
    before = [r for r in learner if int(r["env_steps"]) < steps]
    after = [r for r in learner if int(r["env_steps"]) >= steps]
    f = lambda r, k: float(r[k])
    gap = sum(f(r, "target_max_0") - f(r, "q_0") for r in after) / len(after)
    a2 = sum(f(r, "greedy_a2_0") for r in after) / len(after)
    tests = [r for r in evals if r["final_test"] == "1"]
    final = lambda i: f"{float(tests[i]['mean_return']):+.1f} / {float(tests[i]['stable_fraction']):.3f}" \
        if len(tests) > i else "-"
    algo = re.search(r"algorithm:\s*(\w+)", (run / "config.textproto").read_text()).group(1)
    seed = re.search(r"seed:\s*(\d+)", (run / "config.textproto").read_text()).group(1)
    return (f"| {algo} seed {seed} | {rule(run)} | {gap:+.2f} | {a2:.2f} | {f(before[-1], 'q_0'):.1f} | "
            f"{f(learner[-1], 'q_0'):.1f} | {max(f(r, 'loss') for r in before):.1f} | "
            f"{max(f(r, 'loss') for r in after):.1f} | "
            f"{max(f(r, 'loss') for r in after) / max(f(r, 'loss') for r in before):.2f} | {final(0)} | {final(1)} |")


print("| run | rule | target gap after (target_max_0 - q_0) | greedy a'^2 of agent 0 after | q_0 at the switch | "
      "q_0 at the end | largest loss before | largest loss after | after / before | final test before: "
      "return / stable | after |")
print("|---|---|---|---|---|---|---|---|---|---|---|")
for path in sys.argv[1:]:
    print(summarise(Path(path)))
