#!/usr/bin/env python3
"""response-error: how far each leg's joint response departs from its healthy model, from the transitions
that `rqf-detect-eval --transitions FILE.csv` writes.

For each case (one malfunction mode on one leg, or the healthy run) and each leg and joint k it fits the
detector's response model by least squares on the case's healthy episodes (episode < --before),

    dv = v'_k - v_k  ~  theta . [a_k, a_o, v_k, v_o, q_k, q_o, 1]      (o: the leg's other joint)

(--features adds regressors: `contact` the leg's 18 contact-force values, `full` the whole observation), and
follows the squared error through the case with the detector's exponentially weighted averages (spans in
transitions: --fast, --slow). It prints, per case and leg, the healthy fit's R^2 and the peak after the break
of two statistics: the largest of the two joints' fast/slow error ratios (the detector's error evidence) and
their mean (its added-noise evidence), beside the largest either reached on a healthy leg.

    rqf-detect-eval --checkpoint CKPT --modes noisy:0.3 --healthy 3000 --transitions t.csv
    tools/detect/response_error.py t.csv [--before 400] [--features base|contact|full]

Needs numpy. Exit codes: 0 printed, 2 a bad file or argument.
"""
import argparse
import sys

import numpy as np

OBS = 42
CONTACT = slice(10, 28)  # obs_index::kLegContactForce, 3 bodies x 6 values


def exponential_average(x, span, block=20000):
    """The detector's bias-corrected exponentially weighted mean of x after each sample (span in samples)."""
    alpha = 1.0 / max(1.0, span)
    decay = 1.0 - alpha
    out = np.empty(len(x))
    total, weight = 0.0, 0.0
    for start in range(0, len(x), block):
        chunk = x[start:start + block]
        powers = decay ** np.arange(1, len(chunk) + 1)
        # s_t = decay^t s_0 + alpha * sum_i decay^(t-i) x_i, computed stably within the block
        scaled = np.cumsum(chunk / powers) * powers
        sums = powers * total + alpha * scaled
        weights = powers * weight + alpha * np.cumsum(1.0 / powers) * powers
        out[start:start + len(chunk)] = sums / weights
        total, weight = sums[-1], weights[-1]
    return out


def regressors(rows, k, features):
    o = 1 - k
    q, v = rows[:, 11:13], rows[:, 13:15]
    a = rows[:, 7:9]
    columns = [a[:, k], a[:, o], v[:, k], v[:, o], q[:, k], q[:, o], np.ones(len(rows))]
    if features == "contact":
        columns += list(rows[:, 11 + CONTACT.start:11 + CONTACT.stop].T)
    elif features == "full":
        columns += list(rows[:, 15:11 + OBS].T)
    return np.stack(columns, 1), rows[:, 9 + k] - v[:, k]


def leg_statistics(rows, before, features, fast, slow):
    """Per transition of one leg: (episode, max and mean over joints of fast/slow error ratio, healthy R^2)."""
    episode = rows[:, 3]
    healthy = episode < before
    if healthy.sum() < 100:
        return None
    ratios, r2 = [], []
    for k in range(2):
        x, y = regressors(rows, k, features)
        theta, *_ = np.linalg.lstsq(x[healthy], y[healthy], rcond=None)
        e2 = (y - x @ theta) ** 2
        r2.append(1 - e2[healthy].mean() / y[healthy].var())
        ratios.append((exponential_average(e2, fast) + 1e-9) / (exponential_average(e2, slow) + 1e-9))
    return episode, np.maximum(*ratios), 0.5 * (ratios[0] + ratios[1]), r2


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("csv", help="rqf-detect-eval --transitions output")
    parser.add_argument("--before", type=int, default=400, help="healthy episodes before each break (as given "
                        "to rqf-detect-eval)")
    parser.add_argument("--features", choices=["base", "contact", "full"], default="base")
    parser.add_argument("--fast", type=float, default=2000, help="fast span, transitions (detection.fast_samples)")
    parser.add_argument("--slow", type=float, default=50000, help="slow span, transitions (detection.slow_samples)")
    parser.add_argument("--skip", type=int, default=300, help="episodes of each case not scored (the detector's "
                        "warm-up)")
    args = parser.parse_args(argv)
    try:
        with open(args.csv) as f:
            header = f.readline().strip().split(",")
        if header[:7] != ["case", "mode", "broken_agent", "episode", "step", "agent", "broken"]:
            raise ValueError("not an rqf-detect-eval --transitions file (header " + ",".join(header[:7]) + ")")
        cases = np.loadtxt(args.csv, delimiter=",", skiprows=1, usecols=0, dtype=str)
        data = np.loadtxt(args.csv, delimiter=",", skiprows=1, usecols=range(1, len(header)),
                          converters={1: lambda s: 0.0}, dtype=float)
    except (OSError, ValueError) as e:
        print(f"response-error: {args.csv}: {e}", file=sys.stderr)
        return 2
    data = np.concatenate([np.zeros((len(data), 1)), data], 1)  # column 0: the case, kept as strings apart

    healthy_peak = {"max": 0.0, "mean": 0.0}
    lines = []
    for name in dict.fromkeys(cases):
        rows = data[cases == name]
        broken_agent = int(rows[0, 2])
        for agent in range(4):
            leg = rows[rows[:, 5] == agent]
            if len(leg) < 100:
                continue
            # The model is fitted on the healthy episodes before the break (the healthy run: its first half).
            fit_before = args.before if broken_agent >= 0 else np.median(leg[:, 3])
            statistics = leg_statistics(leg, fit_before, args.features, args.fast, args.slow)
            if statistics is None:
                continue  # too few healthy transitions to fit
            episode, peak_max, peak_mean, r2 = statistics
            scored_healthy = (episode >= args.skip) & ((episode < args.before) | (agent != broken_agent))
            if scored_healthy.any():
                healthy_peak["max"] = max(healthy_peak["max"], peak_max[scored_healthy].max())
                healthy_peak["mean"] = max(healthy_peak["mean"], peak_mean[scored_healthy].max())
            if agent == broken_agent:
                after = episode >= args.before
                if after.any():
                    lines.append(f"{name:<18} leg {agent}  R2 {r2[0]:.2f} {r2[1]:.2f}  after the break: "
                                 f"max-joint ratio peak {peak_max[after].max():.2f}, "
                                 f"mean-of-joints ratio peak {peak_mean[after].max():.2f}")
    print(f"features {args.features}, fast {args.fast:.0f} / slow {args.slow:.0f} transitions")
    print("\n".join(lines))
    print(f"healthy legs (from episode {args.skip} on): max-joint ratio peak {healthy_peak['max']:.2f}, "
          f"mean-of-joints ratio peak {healthy_peak['mean']:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
