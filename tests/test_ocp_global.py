"""The global OCP driver on the two-body example (buoy + plate on a slack tether, unmoored).

Relative truths only (the buoy's hydro data and fit may change): the scan + Brent optimum is
the best of a dense simulated scan. Short settings: a start-up window of 2 periods after one
period of settling (the CLI default is 4 after 3). The time-varying checks (converged,
>= the best constant, re-simulated power = OCP power) run in tests/test_notebook_ocp.py with
the notebook's short settings (one IPOPT continuation of a few minutes is enough per suite).
"""

from __future__ import annotations

import numpy as np
import pytest

from floatsys.models_loader import load_model
from floatsys.ocp import OptimalDamping, optimise
from floatsys.ocp.driver import scan_range, sim_step
from floatsys.ocp.metered import MeteredSystem, simulated_power
from floatsys.ocp.problem import state_problem
from floatsys.ocp.scan import bracket_and_refine
from floatsys.ocp.steady import periodic_steady_state

PERIOD, RAMP = 8.0, 24.0


@pytest.fixture(scope="module")
def two_body():
    return load_model("two_body").build()


def _problem(system, kind: str, window: tuple[float, float]) -> OptimalDamping:
    return OptimalDamping(system, damper="tether", kind=kind, window=window, periodic=False,
                          initial_state=system.run_defaults.get("x0"))


def test_two_body_has_no_periodic_steady_state(two_body) -> None:
    periodic, why = periodic_steady_state(two_body, "tether", period=PERIOD, ramp=RAMP)
    assert not periodic
    assert "surge" in why and "no restoring force" in why


@pytest.mark.slow  # ~90 simulations
def test_constant_damping_is_the_best_of_a_dense_simulated_scan(two_body) -> None:
    window = (RAMP + PERIOD, RAMP + 3 * PERIOD)
    problem = _problem(two_body, "constant", window)
    res = optimise(problem, per_decade=4)
    assert res.attrs["success"], res.attrs["checks"]
    assert res.attrs["solver_status"] == "Brent_Converged"
    b_opt, p_opt = res.attrs["optimal_damping"], float(res["objective"])
    st = state_problem(problem)
    lo, hi = scan_range(st)
    metered = MeteredSystem(two_body, "tether")
    dt = sim_step(window[1], window[0])
    def scan(bs: np.ndarray) -> np.ndarray:
        return np.array([simulated_power(metered, tf=window[1], dt=dt, window=window,
                                         damping=b, x0=st.x0)[0] for b in bs])

    # dense over the whole range (any other peak), then dense around its best point
    dense = np.geomspace(lo, hi, 49)
    powers = scan(dense)
    best = dense[powers.argmax()]
    fine = np.geomspace(best / 1.2, best * 1.2, 17)
    dense, powers = np.append(dense, fine), np.append(powers, scan(fine))
    # not below the best of the dense scan by more than 0.2 %; above it only by what the dense
    # grid's step (1.2 % in b near the peak, a rough curve there) can miss (measured +0.27 %)
    info = (b_opt, p_opt, dense[powers.argmax()], powers.max())
    assert p_opt >= powers.max() * (1 - 2e-3), info
    assert p_opt <= powers.max() * (1 + 1e-2), info
    # the result is the simulation at the optimum, measured alike
    assert res.attrs["check_power_W"] == pytest.approx(p_opt, rel=1e-9)
    assert "tether_tension" in res and res.sizes["scan"] == res.attrs["iterations"]


def test_scan_finds_the_higher_of_two_peaks() -> None:
    """A narrow high peak and a broad low one: the grid brackets the high one and Brent
    resolves it to the tolerance, where a local method started on the broad peak stays."""
    def power(b: float) -> float:
        u = np.log10(b)
        return 1.0 * np.exp(-((u - 3.0) / 0.5) ** 2) + 1.3 * np.exp(-((u - 4.5) / 0.12) ** 2)

    res = bracket_and_refine(power, 1e2, 1e6, per_decade=8)
    b_fine = np.geomspace(10**4.4, 10**4.6, 200001)
    p_true = max(power(b) for b in b_fine[::100])
    assert res.converged
    assert res.b_opt == pytest.approx(10**4.5, rel=2e-3)
    assert res.p_opt == pytest.approx(p_true, rel=1e-6)
    assert res.p_opt > power(1e3) * 1.29
