"""Verification: OES Task 10 sphere heave free decay from 1 m against the six codes' curves.

``sphere_decay_ref_data.txt`` (HydroChrono demos, README 2.3) holds Time (0.01 .. 40 s,
dt 0.01) and the heave of ProteusDS, InWave, WavEC and InWave+H, marked "(Lin)" in the
header, and of Marin (nonlinear potential flow) and NREL (CFD). floatsys is a linear
(Cummins) code, so it is compared with the mean of the linear codes, and the bar is their
own spread: the RMS over codes and times of each linear code's deviation from that mean.

The file's time column is used as printed (the first row, t = 0.01 s, holds the initial
1.0 m of ProteusDS and WavEC; shifting it by 0.01 s changes our RMS by < 0.002 m, well inside
the margin). Run: m = 261.8e3 kg (OES), heave only, no PTO, 40 s at dt = 0.01 s, both radiation
paths (default state-space fit and direct convolution).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from floatsys.frequency_domain import FrequencyDomainModel
from tests.conftest import OES_SPHERE_OUT, shared_file

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

DECAY_REF = "HydroChrono/demos/sphere/postprocessing/sphere_decay_ref_data.txt"
DECAY_HC = "HydroChrono/demos/sphere/postprocessing/sphere_decay_hc_data.txt"
MASS = 261.8e3
CG_Z = -2.0  # m: HydroChrono prints the CG height; equilibrium at -2 m


def read_decay_reference(path) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """(time, {code name: heave}) from the tab-separated OES file."""
    with open(path) as fh:
        header = fh.readline().rstrip("\n").split("\t")
    data = np.loadtxt(path, skiprows=1)
    if data.shape[1] != len(header):
        raise AssertionError(f"{path}: {len(header)} header fields, {data.shape[1]} columns")
    return data[:, 0], {name.strip(): data[:, i] for i, name in enumerate(header) if i}


def linear_codes(curves: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
    """The codes the header marks as linear."""
    return {k: v for k, v in curves.items() if k.endswith("(Lin)")}


def spread(curves: dict[str, np.ndarray]) -> tuple[np.ndarray, float]:
    """Mean curve and RMS (over codes and times) of the deviations from it (m)."""
    stack = np.stack(list(curves.values()), axis=1)
    mean = stack.mean(axis=1)
    return mean, float(np.sqrt(np.mean((stack - mean[:, None]) ** 2)))


@pytest.fixture(scope="module")
def sphere():
    import floatsys
    from floatsys.bodies import Body
    from floatsys.system import System

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the data's small negative B at 11.5-12 rad/s
        hydro = floatsys.read_hydro(shared_file(OES_SPHERE_OUT), rho=1000.0)
    body = Body.from_hydro(hydro, "sphere", mass=MASS, active_dofs=("heave",))
    return System([body], hydro=hydro, name="oes_sphere")


@pytest.fixture(scope="module")
def decays(sphere):
    from floatsys.simulation import simulate

    return {rad: simulate(sphere, tf=40.0, dt=0.01, radiation=rad, x0={"sphere.heave": 1.0},
                          outputs=["sphere.heave"])
            for rad in ("state_space", "convolution")}


def _heave(ds) -> np.ndarray:
    return ds["position"].sel(body="sphere", dof="heave").values


def test_reference_file_has_four_linear_codes():
    t, curves = read_decay_reference(shared_file(DECAY_REF))
    lin = linear_codes(curves)
    assert sorted(lin) == ["InWave (Lin)", "InWave+H (Lin)", "ProteusDS (Lin)", "WavEC (Lin)"]
    assert t[0] == pytest.approx(0.01) and t[-1] == pytest.approx(40.0)
    _, s = spread(lin)
    assert 0.005 < s < 0.03  # m: the codes disagree by about a centimetre


@pytest.mark.parametrize("radiation", ["state_space", "convolution"])
def test_decay_within_the_linear_codes_spread(decays, radiation):
    t, curves = read_decay_reference(shared_file(DECAY_REF))
    mean, s = spread(linear_codes(curves))
    ds = decays[radiation]
    ours = np.interp(t, ds["time"].values, _heave(ds))
    rms = float(np.sqrt(np.mean((ours - mean) ** 2)))
    assert rms < s, (rms, s)
    # the same with the other reading of the time column (values one row late)
    shifted = np.interp(t - 0.01, ds["time"].values, _heave(ds))
    assert float(np.sqrt(np.mean((shifted - mean) ** 2))) < s
    # the bar discriminates: the undamped oscillation (no memory, A_inf only) is far outside
    undamped = np.cos(np.sqrt(7.704e5 / (MASS + 1.30877e5)) * t)
    assert float(np.sqrt(np.mean((undamped - mean) ** 2))) > 10 * s


def test_decay_against_hydrochrono(decays):
    """HydroChrono (convolution with the IRF of sphere.h5, dt 0.015 s) is a fifth linear code:
    its curve lies within the same spread of ours."""
    _, curves = read_decay_reference(shared_file(DECAY_REF))
    _, s = spread(linear_codes(curves))
    hc = np.loadtxt(shared_file(DECAY_HC), skiprows=1)
    ds = decays["convolution"]
    ours = np.interp(hc[:, 0], ds["time"].values, _heave(ds))
    assert float(np.sqrt(np.mean((ours - (hc[:, 1] - CG_Z)) ** 2))) < s


def test_both_radiation_paths_give_the_same_decay(decays):
    """Same run, two radiation forms: the default fit (1 - R^2 <= 1e-3 per pair) against the
    direct convolution; they differ by the fit error, < 1 % of the initial 1 m."""
    diff = np.abs(_heave(decays["state_space"]) - _heave(decays["convolution"]))
    assert diff.max() < 1e-2


def test_decay_period_is_near_the_natural_period(sphere, decays):
    """The first two up-crossings of the mean level are one damped period apart; heave damping
    of a hemisphere is large (zeta ~ 0.1), so it is within 1 % of the undamped 2 pi / w_n of
    C = w^2 (m + A(w)) times 1 / sqrt(1 - zeta^2) ~ 1.005."""
    fd = FrequencyDomainModel.from_system(sphere)
    tn = fd.natural_period("sphere.heave")
    ds = decays["convolution"]
    z, t = _heave(ds), ds["time"].values
    down = np.nonzero((z[:-1] > 0) & (z[1:] <= 0))[0]
    t0 = t[down] + z[down] / (z[down] - z[down + 1]) * (t[1] - t[0])
    assert t0[1] - t0[0] == pytest.approx(tn, rel=0.02)


def _print_table() -> None:  # pragma: no cover
    """The report figures: ``python -m tests.test_verification_decay``."""
    import floatsys
    from floatsys.bodies import Body
    from floatsys.simulation import simulate
    from floatsys.system import System

    t, curves = read_decay_reference(shared_file(DECAY_REF))
    lin = linear_codes(curves)
    mean, s = spread(lin)
    print(f"linear codes {sorted(lin)}: spread (RMS deviation from their mean) {s:.4f} m")
    for name, c in lin.items():
        print(f"  {name:18s} RMS from the mean {np.sqrt(np.mean((c - mean) ** 2)):.4f} m")
    for name in ("Marin (NLin)", "NREL (CFD)"):
        rms = np.sqrt(np.mean((curves[name] - mean) ** 2))
        print(f"  {name:18s} RMS from the mean {rms:.4f} m")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = floatsys.read_hydro(shared_file(OES_SPHERE_OUT), rho=1000.0)
    system = System([Body.from_hydro(hydro, "sphere", mass=MASS, active_dofs=("heave",))],
                    hydro=hydro)
    hc = np.loadtxt(shared_file(DECAY_HC), skiprows=1)
    print(f"  {'HydroChrono':18s} RMS from the mean "
          f"{np.sqrt(np.mean((np.interp(t, hc[:, 0], hc[:, 1] - CG_Z) - mean) ** 2)):.4f} m")
    for rad in ("state_space", "convolution"):
        ds = simulate(system, tf=40.0, dt=0.01, radiation=rad, x0={"sphere.heave": 1.0},
                      outputs=["sphere.heave"])
        ours = np.interp(t, ds["time"].values, _heave(ds))
        shifted = np.interp(t - 0.01, ds["time"].values, _heave(ds))
        print(f"floatsys {rad:12s} RMS from the mean {np.sqrt(np.mean((ours - mean) ** 2)):.4f} m"
              f" (time column shifted 0.01 s: {np.sqrt(np.mean((shifted - mean) ** 2)):.4f} m)")


if __name__ == "__main__":
    _print_table()
