"""The paper's Table I ("Average metrics with 95% confidence intervals for three runs upon training
completion"), as printed in its LaTeX source: /work/shared/seed/000_14688447bf7a5fbd.txt, lines 299-302
(table label experiment_results). (mean, 95% CI half-width) per algorithm and phase; 1000 greedy test
episodes at 30k and 60k training episodes, three runs."""

PAPER_SOURCE = "paper Table I (seed/000_14688447bf7a5fbd.txt, lines 299-302)"
PAPER_RUNS = 3
PAPER_TEST_EPISODES = 1000

# algorithm -> phase ("before", "after") -> metric ("reward", "stable") -> (mean, ci95)
PAPER_TABLE1 = {
    "IQF": {"before": {"reward": (566.43, 15.64), "stable": (0.98, 0.00)},
            "after": {"reward": (380.76, 217.52), "stable": (0.87, 0.08)}},
    "RQF": {"before": {"reward": (663.74, 48.24), "stable": (0.87, 0.05)},
            "after": {"reward": (732.63, 51.19), "stable": (0.88, 0.05)}},
}
