"""The slope law's fit (analysis.theory.fit_slope_law, Supp. Fig. 10b): it recovers
known lambdas from noisy slopes, with standard errors that match their scatter."""
from __future__ import annotations

import numpy as np
import pytest

from organoid_cli.analysis.theory import LAMBDA1, LAMBDA2, fit_slope_law, slope_line


def test_fit_recovers_the_paper_lambdas_from_exact_slopes():
    d = np.linspace(-1.2, 1.0, 12)
    law = fit_slope_law(d, slope_line(d, 0.0))
    assert law["lambda1"] == pytest.approx(LAMBDA1, abs=1e-12) and law["lambda2"] == pytest.approx(LAMBDA2, abs=1e-12)
    assert law["rms"] < 1e-12 and law["n"] == 12 and law["se1"] < 1e-10


def test_standard_errors_match_the_scatter_of_repeated_fits():
    """500 fits of 40 slopes with noise 0.05: the lambdas' spread over the fits equals the
    mean reported standard error within 15 % (the s.d. of a 500-sample s.d. is 3 %), and
    the mean fit is unbiased within 4 standard errors of the mean."""
    rng = np.random.default_rng(7)
    d = rng.uniform(-1.5, 1.0, 40)
    fits = [fit_slope_law(d, slope_line(d, 0.0) + rng.normal(0.0, 0.05, d.size)) for _ in range(500)]
    for key, se, true in (("lambda1", "se1", LAMBDA1), ("lambda2", "se2", LAMBDA2)):
        values = np.array([f[key] for f in fits])
        mean_se = np.mean([f[se] for f in fits])
        assert values.std(ddof=1) == pytest.approx(mean_se, rel=0.15)
        assert abs(values.mean() - true) < 4 * mean_se / np.sqrt(len(fits))


def test_fit_ignores_missing_slopes_and_refuses_a_single_tension():
    law = fit_slope_law([0.0, 0.5, np.nan, 1.0], [0.1, 0.2, 5.0, np.nan])
    assert law["n"] == 2 and np.isnan(law["se1"]) and law["lambda2"] == pytest.approx(0.2)
    with pytest.raises(ValueError, match="at least 2"):
        fit_slope_law([0.3, 0.3], [0.1, 0.2])


def test_collapse_statistics_of_known_points():
    """y = 0.9 x + 0.05 exactly: the line, r = 1, and the rms distance from the identity
    sqrt(mean((0.05 - 0.1 x)^2)) by hand; a noisy copy lowers r as its variance says."""
    from organoid_cli.analysis.theory import collapse_statistics

    x = np.linspace(-0.4, 0.6, 101)
    st = collapse_statistics(x, 0.9 * x + 0.05)
    assert st["slope"] == pytest.approx(0.9, abs=1e-12) and st["offset"] == pytest.approx(0.05, abs=1e-12)
    assert st["correlation"] == pytest.approx(1.0, abs=1e-12) and st["n"] == 101
    assert st["rms"] == pytest.approx(np.sqrt(np.mean((0.05 - 0.1 * x) ** 2)), rel=1e-12)
    assert st["mean_offset"] == pytest.approx(0.05 - 0.1 * x.mean(), abs=1e-12)
    rng = np.random.default_rng(3)
    xs = rng.normal(0.0, 0.2, 20000)
    noisy = collapse_statistics(np.append(xs, np.nan), np.append(xs + rng.normal(0.0, 0.2, xs.size), 1.0))
    assert noisy["n"] == 20000 and noisy["correlation"] == pytest.approx(np.sqrt(0.5), abs=0.01)
    with pytest.raises(ValueError, match="at least 2"):
        collapse_statistics([0.1, 0.1], [0.0, 1.0])
