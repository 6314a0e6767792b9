"""Mean and 95% confidence interval over seeds (Student t, n - 1 degrees of freedom), without scipy
(not a dependency of the project: deploy/setup.sh installs numpy and matplotlib only); for a fraction (the
stable fraction) the same interval clipped to [0, 1]."""

import math


def student_t_pdf(x, dof):
    log_norm = math.lgamma((dof + 1) / 2) - math.lgamma(dof / 2) - 0.5 * math.log(dof * math.pi)
    return math.exp(log_norm - (dof + 1) / 2 * math.log1p(x * x / dof))


def student_t_cdf(x, dof):
    """P(T <= x) by Simpson's rule on [0, |x|] (the density is smooth there; 4000 panels give ~1e-9)."""
    a = abs(x)
    n = 4000
    h = a / n
    s = student_t_pdf(0, dof) + student_t_pdf(a, dof)
    for i in range(1, n):
        s += (4 if i % 2 else 2) * student_t_pdf(i * h, dof)
    half = s * h / 3
    return 0.5 + half if x >= 0 else 0.5 - half


def student_t_quantile(p, dof):
    """The x with P(T <= x) = p, for 0.5 < p < 1, by bisection (to 1e-9)."""
    if not 0.5 < p < 1 or dof < 1:
        raise ValueError(f"student_t_quantile needs 0.5 < p < 1 and dof >= 1 (got p={p}, dof={dof})")
    lo, hi = 0.0, 1.0
    while student_t_cdf(hi, dof) < p:
        hi *= 2
    while hi - lo > 1e-9:
        mid = (lo + hi) / 2
        if student_t_cdf(mid, dof) < p:
            lo = mid
        else:
            hi = mid
    return (lo + hi) / 2


def mean_ci95(values):
    """(mean, half-width of the 95% CI, n); the half-width is None for fewer than 2 values."""
    n = len(values)
    if n == 0:
        return None, None, 0
    mean = sum(values) / n
    if n < 2:
        return mean, None, n
    var = sum((v - mean) ** 2 for v in values) / (n - 1)
    return mean, student_t_quantile(0.975, n - 1) * math.sqrt(var / n), n


def proportion_interval(mean, ci):
    """(low, high): the t interval mean +- ci of a fraction over seeds, intersected with [0, 1].

    Why this interval for a stable fraction: what it estimates (a setting's expected fraction of test episodes
    never upside down) lies in [0, 1], so the intersection covers it exactly when the t interval does -- the
    same coverage, without the impossible bounds that two or three seeds give ("0.85 +- 1.91"). A binomial
    interval (Wilson, Clopper-Pearson) would treat the seeds' episodes as one sample and leave out the spread
    between seeds, the larger part here (1,000 test episodes per seed, seeds far apart)."""
    return max(0.0, mean - ci), min(1.0, mean + ci)


def format_proportion(mean, ci, digits=2):
    """'0.85 [0.60, 1.00]' (the clipped interval of proportion_interval); one seed: '0.85 (1 seed, no CI)'."""
    if mean is None:
        return "no data"
    if ci is None:
        return f"{mean:.{digits}f} (1 seed, no CI)"
    low, high = proportion_interval(mean, ci)
    return f"{mean:.{digits}f} [{low:.{digits}f}, {high:.{digits}f}]"
