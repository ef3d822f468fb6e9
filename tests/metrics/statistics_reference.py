#!/usr/bin/python3
# Regenerates the SciPy reference values in statistics_test.cpp (Debian 12: python3-scipy 1.10):
#   /usr/bin/python3 tests/metrics/statistics_reference.py
# Mann-Whitney and Wilcoxon from scipy.stats; the bootstrap distribution of the median by
# enumerating every one of the n^n resamples (an independent computation), and SciPy's own
# percentile bootstrap with many resamples as a rough cross-check.
import itertools
import numpy as np
from scipy import stats

mwu_cases = [
    ([1.5, 2.25, 3.0], [4.0, 5.5, 6.0]),
    ([0.31, 0.12, 0.45, 0.27, 0.39], [0.22, 0.51, 0.48, 0.66, 0.58]),
    ([12.1, 13.4, 9.8, 11.0, 14.2, 10.5, 12.9], [13.0, 15.1, 14.8, 12.2, 16.3, 15.5]),
    ([1.0, 2.0, 2.0, 3.0, 4.0], [2.0, 3.0, 5.0, 6.0, 6.0]),  # ties: asymptotic
    (list(np.round(np.linspace(0.1, 2.0, 10) ** 1.3, 6)), list(np.round(np.linspace(0.5, 2.4, 9) ** 1.1, 6))),
]
wil_cases = [
    [0.8, -0.3, 1.7, 2.2, 0.5],
    [-1.2, -0.4, -2.5, -0.9, -3.1, -0.2, -1.7, 0.6],
    [0.5, -0.5, 1.25, 2.0, -0.75, 3.0],          # ties in |d|: asymptotic here
    [0.0, 1.1, 2.3, -0.4, 0.9, 1.8, 2.7],        # a zero: asymptotic, zero dropped
]
print("// Mann-Whitney: x, y, {two-sided, less, greater} p, U1, method")
for x, y in mwu_cases:
    ps = [stats.mannwhitneyu(x, y, alternative=a).pvalue for a in ("two-sided", "less", "greater")]
    u = stats.mannwhitneyu(x, y).statistic
    print(x, y, ["%.17g" % p for p in ps], u)
print("// Wilcoxon: d, {two-sided, less, greater} p, statistics")
for d in wil_cases:
    # urtrace takes the normal approximation for ties in |d| (SciPy 1.10 keeps "exact" there,
    # which it documents as inexact), so ask SciPy for it
    ties = len(set(abs(v) for v in d)) < len(d)
    method = "approx" if ties else "auto"
    rs = [stats.wilcoxon(d, alternative=a, zero_method="wilcox", method=method)
          for a in ("two-sided", "less", "greater")]
    print(d, ["%.17g" % r.pvalue for r in rs], [r.statistic for r in rs])

def enumerate_medians(x):
    n = len(x)
    dist = {}
    for idx in itertools.product(range(n), repeat=n):
        m = float(np.median([x[i] for i in idx]))
        dist[m] = dist.get(m, 0) + 1
    total = n ** n
    return sorted((v, c / total) for v, c in dist.items())

for x in ([3.0, 1.0, 4.0, 1.5, 9.0], [2.0, 7.0, 1.0, 8.0, 2.5, 6.0], [5.0, 5.0, 2.0, 9.0]):
    d = enumerate_medians(x)
    print("// bootstrap medians of", x, ":", len(d), "values")
    print("values", ["%.17g" % v for v, _ in d])
    print("probs", ["%.17g" % p for _, p in d])
    r = stats.bootstrap((np.array(x),), np.median, n_resamples=200000, method="percentile",
                        confidence_level=0.9, random_state=np.random.default_rng(1))
    print("scipy percentile 90%:", r.confidence_interval)
