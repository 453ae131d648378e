"""Confidence intervals for Monte-Carlo results: one place for every script that quotes a number.

Every interval is a bootstrap over seeds (runs are the independent units), BCa where it is defined
(scipy.stats.bootstrap, Efron & Tibshirani 1993, ch. 14) and the percentile interval where BCa is
degenerate (e.g. all resampled statistics equal). Comparisons between two schemes are *paired*: the
two samples are the same seeds, resampled together, so the difference carries the seed-to-seed
correlation of the shared truth and random streams (its interval is much narrower than the two
intervals side by side). Resampling uses a fixed generator seed, so a report is reproducible.

    interval(values, stat="median")          -> Interval(value, low, high)
    paired_difference(a, b, stat="median")   -> Interval of stat(a) - stat(b) over the same seeds
    paired_ratio(a, b, stat="median")        -> Interval of stat(a) / stat(b)
    ranking_verdict(diff)                    -> "<", ">" or "~" (only where the interval excludes 0)
"""
from dataclasses import dataclass

import numpy as np
from scipy import stats as _st

RESAMPLES = 10_000
CONFIDENCE = 0.95
RNG_SEED = 20261220  # fixed: the same table twice gives the same intervals


@dataclass(frozen=True)
class Interval:
    value: float
    low: float
    high: float

    def excludes(self, x):
        return x < self.low or x > self.high

    def fmt(self, digits=3):
        f = f"{{:.{digits}g}}" if digits < 0 else f"{{:.{digits}f}}"
        return f"{f.format(self.value)} [{f.format(self.low)}, {f.format(self.high)}]"


_STATS = {"median": np.median, "mean": np.mean}


def _stat(name):
    if name not in _STATS:
        raise ValueError(f"stat must be one of {sorted(_STATS)}, not {name!r}")
    return _STATS[name]


def _clean(values, what):
    v = np.asarray(values, dtype=float)
    if v.ndim != 1 or v.size < 2:
        raise ValueError(f"{what}: need at least 2 runs, got {v.size}")
    if not np.all(np.isfinite(v)):
        raise ValueError(f"{what}: {int(np.sum(~np.isfinite(v)))} non-finite value(s); a result is right or an error")
    return v


def _boot(data, fn, paired):
    """BCa bootstrap of fn over data (a tuple of equal-length samples); percentile when BCa degenerates."""
    rng = np.random.default_rng(RNG_SEED)
    kw = dict(n_resamples=RESAMPLES, confidence_level=CONFIDENCE, vectorized=True, axis=-1, paired=paired,
              random_state=rng)
    with np.errstate(invalid="ignore", divide="ignore"):
        try:
            r = _st.bootstrap(data, fn, method="BCa", **kw)
            lo, hi = r.confidence_interval
            if np.isfinite(lo) and np.isfinite(hi):
                return float(lo), float(hi)
        except Exception:  # BCa's jackknife can be degenerate (ties): fall back below
            pass
        r = _st.bootstrap(data, fn, method="percentile", **dict(kw, random_state=np.random.default_rng(RNG_SEED)))
    lo, hi = r.confidence_interval
    return float(lo), float(hi)


def interval(values, stat="median"):
    """The statistic of one sample of runs with its 95 % bootstrap interval."""
    v = _clean(values, "interval")
    f = _stat(stat)
    if np.all(v == v[0]):
        return Interval(float(v[0]), float(v[0]), float(v[0]))
    lo, hi = _boot((v,), lambda x, axis=-1: f(x, axis=axis), paired=False)
    return Interval(float(f(v)), lo, hi)


def _paired(a, b, stat, combine, name):
    a, b = _clean(a, name + " a"), _clean(b, name + " b")
    if a.size != b.size:
        raise ValueError(f"{name}: paired samples need the same seeds ({a.size} vs {b.size} runs)")
    f = _stat(stat)
    value = float(combine(f(a), f(b)))
    if np.all(a == b):
        return Interval(value, value, value)
    lo, hi = _boot((a, b), lambda x, y, axis=-1: combine(f(x, axis=axis), f(y, axis=axis)), paired=True)
    return Interval(value, lo, hi)


def paired_difference(a, b, stat="median"):
    """stat(a) - stat(b) over the same seeds (a[i] and b[i] from seed i), with its paired interval."""
    return _paired(a, b, stat, lambda x, y: x - y, "paired_difference")


def paired_ratio(a, b, stat="median"):
    """stat(a) / stat(b) over the same seeds, with its paired interval."""
    return _paired(a, b, stat, lambda x, y: x / y, "paired_ratio")


def ranking_verdict(diff):
    """'<' when a is below b (interval of a - b entirely below 0), '>' above, '~' not distinguishable."""
    if diff.high < 0:
        return "<"
    if diff.low > 0:
        return ">"
    return "~"


def nees_band(runs, dim=2, confidence=CONFIDENCE):
    """The chi-square band of the mean NEES over `runs` consistent runs of a dim-D estimate (SPEC 6)."""
    lo = _st.chi2.ppf((1 - confidence) / 2, dim * runs) / runs
    hi = _st.chi2.ppf(1 - (1 - confidence) / 2, dim * runs) / runs
    return float(lo), float(hi)


def median_interval_percentile(values, resamples=2000):
    """The median's 95 % percentile-bootstrap interval, vectorised: for the thousands of grid points of a sweep
    figure, where BCa per point would take minutes. (low, high); (nan, nan) for fewer than 2 runs."""
    v = np.asarray(values, dtype=float)
    if v.size < 2:
        return float("nan"), float("nan")
    v = _clean(v, "median_interval_percentile")
    if np.all(v == v[0]):
        return float(v[0]), float(v[0])
    idx = np.random.default_rng(RNG_SEED).integers(0, v.size, size=(resamples, v.size))
    lo, hi = np.quantile(np.median(v[idx], axis=1), [(1 - CONFIDENCE) / 2, 1 - (1 - CONFIDENCE) / 2])
    return float(lo), float(hi)
