"""studies.metrics takes its kurtosis from scipy.stats, keeping the definition m4 / m2^2."""
import numpy as np
import pytest

from studies.metrics import signal_stats


def test_kurtosis_is_pearsons_m4_over_m2_squared_from_scipy(monkeypatch):
    import scipy.stats
    rng = np.random.default_rng(7)
    x = rng.normal(size=5000)
    x[::250] += 25.0                       # impacts: a heavy-tailed, bearing-like record
    d = x - x.mean()
    by_hand = np.mean(d ** 4) / np.mean(d ** 2) ** 2
    assert by_hand > 10                    # far from a Gaussian's 3: the definition matters
    assert signal_stats(x)["kurtosis"] == pytest.approx(by_hand, rel=1e-12)
    calls = []
    real = scipy.stats.kurtosis

    def spy(*a, **k):
        calls.append(k)
        return real(*a, **k)

    monkeypatch.setattr(scipy.stats, "kurtosis", spy)
    signal_stats(x)
    assert calls == [{"fisher": False, "bias": True}]
    # a sine: 1.5 (m4/m2^2 = (3/8) a^4 / (a^2/2)^2)
    assert signal_stats(np.sin(2 * np.pi * np.arange(4000) / 40))["kurtosis"] == \
        pytest.approx(1.5, rel=1e-12)
