"""HFB-320 longitudinal flight test (real data with turbulence; Jategaonkar's test case 4):
output error from the book's start values, then filter error from the output-error estimates."""
import functools

import numpy as np

import alexcore as ac
from reference_models import hfb320_data, hfb320_model


@functools.lru_cache(maxsize=1)
def fits(shared):
    t, u, y = hfb320_data(shared)
    oe = ac.fit(hfb320_model(), t, u, y, progress=False)
    start = {name: e.value for name, e in oe.parameters.items()}
    fe = ac.fit(hfb320_model(start), t, u, y, method="filter-error", tolerance=1e-5,
                process_noise={"V": 0.02, "alpha": 0.002, "theta": 0.02, "q": 0.02}, progress=False)
    return oe, fe


def test_output_error_converges_with_plausible_derivatives_and_coloured_residuals(shared):
    oe, _ = fits(shared)
    assert oe.converged and oe.cost < oe.cost_initial - 1000
    p = {n: e.value for n, e in oe.parameters.items()}
    assert p["CLa"] > 2.5 and p["Cma"] < 0 and p["Cmq"] < 0 and p["Cmde"] < 0 and p["CDa"] > 0
    assert all(0 < e.std < abs(e.value) for n, e in oe.parameters.items() if n != "CmV")
    # The V-derivatives and the zero terms are nearly collinear on a record at almost constant speed.
    a, b, r = oe.most_correlated()
    assert abs(r) > 0.9 and (a, b) in [(x, y) for x, y, _ in oe.highly_correlated]
    # Turbulence the model does not contain: the residuals are far from white.
    assert all(c.ljung_box_p < 1e-6 for c in oe.channels.values())


def test_filter_error_fits_the_turbulence_and_whitens_the_residuals(shared):
    oe, fe = fits(shared)
    assert fe.converged
    assert fe.cost < oe.cost - 1000                     # the likelihood gains from the process noise
    p = {n: e.value for n, e in fe.parameters.items()}
    assert 4.0 < p["CLa"] < 5.5
    assert -1.5 < p["Cma"] < 0 and -40 < p["Cmq"] < -10 and p["Cmde"] < 0
    assert all(np.isfinite(e.std) and e.std > 0 for n, e in fe.parameters.items() if not n.startswith("F."))
    assert fe.process_noise["V"] > 0 and fe.process_noise["q"] > 0
    q_oe = np.array([c.ljung_box for c in oe.channels.values()])
    q_fe = np.array([c.ljung_box for c in fe.channels.values()])
    assert np.all(q_fe < q_oe) and q_fe.sum() < 0.25 * q_oe.sum()
    assert fe.residuals.shape == (601, 7) and np.all(np.isfinite(fe.residuals))
