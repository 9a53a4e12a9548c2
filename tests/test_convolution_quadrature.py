"""The memory integral's quadrature (floatsys.convolution.stage_weights) against the exact
integral of a sharp kernel: product integration (velocity linear between samples, kernel
integrated exactly) is what removes the trapezoid's O(dt^2 (K v)'') error."""

from __future__ import annotations

import numpy as np
import pytest

from floatsys.convolution import stage_weights

LAMBDA = 8.0  # 1/s: K = exp(-LAMBDA tau) decays in 0.125 s, like the buoy's surge kernel
OMEGA = 0.8  # rad/s: the velocity is a wave-frequency sinusoid
DT = 0.1


def _kernel(tau: np.ndarray) -> np.ndarray:
    return np.exp(-LAMBDA * tau)[:, None, None]


def _exact(t_end: float) -> float:
    """int_0^T exp(-l (T - s)) sin(w s) ds."""
    lam, w = LAMBDA, OMEGA
    return (lam * np.sin(w * t_end) - w * np.cos(w * t_end)
            + w * np.exp(-lam * t_end)) / (lam**2 + w**2)


def _discrete(weights, k: int, c: int) -> float:
    """mu at t_k + c dt / 2 from the samples v_0..v_k and the stage's own velocity."""
    t = DT * np.arange(k + 1)
    v = np.sin(OMEGA * t)
    w = weights.full.shape[1]
    lags = np.arange(min(k + 1, w))
    mu = float(np.sum(weights.full[c, lags, 0, 0] * v[k - lags]))
    if k == 0:
        mu -= weights.first[c, 0, 0] * v[0]
    elif k < w:
        mu -= weights.oldest[c, k, 0, 0] * v[0]
    return mu + weights.own[c, 0, 0] * np.sin(OMEGA * (t[-1] + c * DT / 2))


@pytest.mark.parametrize("k", [0, 1, 7, 40, 300])
@pytest.mark.parametrize("c", [0, 1, 2])
def test_product_integration_is_exact_for_the_interpolated_velocity(k, c):
    linear = stage_weights(_kernel, DT, 20.0, "linear")
    trap = stage_weights(_kernel, DT, 20.0, "trapezoid")
    t_end = k * DT + c * DT / 2
    exact = _exact(t_end)
    if t_end == 0.0:
        assert _discrete(linear, k, c) == 0.0 == _discrete(trap, k, c)
        return
    err_lin = abs(_discrete(linear, k, c) - exact)
    err_trap = abs(_discrete(trap, k, c) - exact)
    scale = 1.0 / LAMBDA  # size of the integral
    # linear: the velocity's interpolation error (w dt)^2 / 8 plus the fine grid's h^2 term
    assert err_lin < 2e-3 * scale
    # the trapezoid on K v is limited by the kernel's curvature, (l dt)^2 / 12 ~ 5 %
    assert err_trap > 5 * err_lin or err_trap < 1e-12


def test_trapezoid_weights_are_the_reference_rule():
    """quadrature='trapezoid' is dt K(lag), halved at the ends, and c dt K(0) / 2 for v_s."""
    wts = stage_weights(_kernel, DT, 5.0, "trapezoid")
    w = wts.full.shape[1]
    for c, off in enumerate((0.0, DT / 2, DT)):
        lags = off + DT * np.arange(w)
        np.testing.assert_allclose(wts.full[c, 1:, 0, 0], DT * np.exp(-LAMBDA * lags[1:]),
                                   rtol=1e-14)
        assert wts.full[c, 0, 0, 0] == pytest.approx((DT + off) / 2 * np.exp(-LAMBDA * off),
                                                     rel=1e-14)
        assert wts.own[c, 0, 0] == pytest.approx(off / 2, rel=1e-14, abs=0.0)
