"""Verification: regular-wave steady state vs the frequency-domain RAO of the same hydro data.

Case 1, heave: the OES Task 10 sphere (WAMIT ``.out``, rho 1000, g 9.81, m = 261.8e3 kg),
nine frequencies 0.6 .. 2.4 rad/s spanning the heave resonance (natural period 4.37 s).
Case 2, coupled surge/heave/pitch: the same sphere data with its reference point 2 m below the
centre (the data's origin), so surge and pitch are coupled through A15/B15 and the excitation;
pitch inertia 2.6e6 kg m^2 (an assumption: the OES case is heave only), a surge spring/damper
and a pitch damper to ground (LinearPTO) so that the surge and pitch modes, which radiate
little, settle within the run; eight frequencies 0.4 .. 2.5 rad/s spanning the coupled
surge-pitch and the heave resonances.

Both radiation paths are run on the same system: the fitted state space (cvodes) and the
direct convolution (RK4 + trapezoid, dt = T / 100). Linear case: no drag, no tether.

Tolerances (complex amplitude, so phase is included: ``|X_sim - X_fd| / |X_fd|``):
- against the hydro data's RAO: the issue's 0.5 %. Error budget: the state-space fit
  (1 - R^2 <= 1e-5 per pair, max order 12) changes A(w), B(w) by <= 0.2 % of the impedance near
  resonance; the convolution's trapezoid error is O((w dt)^2 / 12) ~ 3e-4 and the IRF transform
  (tail treatment) adds ~1e-4.
- state space against its own fit's RAO (``radiation="fit"``), which leaves only the integrator
  (rtol 1e-6) and the transient left after 25 periods beyond a 5-period ramp: 2e-4.
Amplitudes by least squares over the last 3 whole periods (mean fitted; surge with a drift).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from floatsys.frequency_domain import FrequencyDomainModel, harmonic_fit
from tests.conftest import OES_SPHERE_OUT, shared_file

MASS = 261.8e3  # kg, OES Task 10
AMPLITUDE = 1.0  # m
N_PERIODS = 30
RAMP_PERIODS = 5
STEPS_PER_PERIOD = 100
FIT_PERIODS = 3
RAO_TOL = 5e-3
FIT_TOL = 2e-4
HEAVE_OMEGAS = (0.6, 0.8, 1.0, 1.2, 1.35, 1.45, 1.6, 1.9, 2.4)
COUPLED_OMEGAS = (0.4, 0.7, 1.0, 1.2, 1.3, 1.45, 1.7, 2.5)
COUPLED_DOFS = ("surge", "heave", "pitch")
PITCH_INERTIA = 2.6e6  # kg m^2
#: surge spring (N/m) and damper (N s/m): a ~40 s surge period, ~25 % of critical damping
SURGE_SPRING, SURGE_DAMPER = 1.0e4, 3.0e4
#: pitch damper (N m s/rad), ~10 % of critical for C55 = 5.1e6 N m/rad, I + A55 ~ 3.3e6 kg m^2
PITCH_DAMPER = 8.0e5


@pytest.fixture(scope="module")
def hydro():
    import floatsys

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the data's small negative B at 11.5-12 rad/s
        return floatsys.read_hydro(shared_file(OES_SPHERE_OUT), rho=1000.0)


@pytest.fixture(scope="module")
def heave_fit(hydro):
    import floatsys

    return floatsys.fit_radiation(hydro, dofs=["sphere.heave"], tolerance=1e-5, max_order=12)


@pytest.fixture(scope="module")
def coupled_fit(hydro):
    import floatsys

    return floatsys.fit_radiation(hydro, dofs=[f"sphere.{d}" for d in COUPLED_DOFS],
                                  tolerance=1e-5, max_order=12)


def _system(hydro, fit, omega: float, dofs: tuple[str, ...]):
    from floatsys.bodies import Body
    from floatsys.connections import LinearPTO
    from floatsys.system import System
    from floatsys.waves import RegularWave

    period = 2 * math.pi / omega
    body = Body.from_hydro(hydro, "sphere", mass=MASS, inertia=np.diag([PITCH_INERTIA] * 3),
                           active_dofs=dofs)
    ptos = []
    if "surge" in dofs:
        ptos.append(LinearPTO("surge_line", "sphere", dof_a="surge", stiffness=SURGE_SPRING,
                              damping=SURGE_DAMPER))
    if "pitch" in dofs:
        ptos.append(LinearPTO("pitch_damper", "sphere", dof_a="pitch", damping=PITCH_DAMPER))
    wave = RegularWave(AMPLITUDE, period, ramp_time=RAMP_PERIODS * period, g=hydro.attrs["g"])
    return System([body], hydro=hydro, radiation_fit=fit, wave=wave, ptos=ptos, name="sphere")


def steady_state(system, omega: float, radiation: str) -> np.ndarray:
    """Complex steady-state amplitudes of the system's DOFs (order of ``system.dofs``)."""
    from floatsys.simulate import simulate

    period = 2 * math.pi / omega
    dt = period / STEPS_PER_PERIOD
    ds = simulate(system, tf=N_PERIODS * STEPS_PER_PERIOD * dt, dt=dt, radiation=radiation,
                  outputs=list(system.dofs))
    t = ds["time"].values
    out = []
    for label in system.dofs:
        body, _, dof = label.rpartition(".")
        y = ds["position"].sel(body=body, dof=dof).values
        out.append(harmonic_fit(t, y, omega, periods=FIT_PERIODS, trend=dof == "surge"))
    return np.array(out)


def compare(hydro, fit, omega: float, dofs: tuple[str, ...]) -> dict[str, np.ndarray]:
    """Truths and both paths' steady states at one frequency (used by the tests and report)."""
    system = _system(hydro, fit, omega, dofs)
    truth = FrequencyDomainModel.from_system(system).response(omega, AMPLITUDE)[0]
    own_fit = FrequencyDomainModel.from_system(system, radiation="fit").response(omega,
                                                                                 AMPLITUDE)[0]
    return {"truth": truth, "fit": own_fit,
            "state_space": steady_state(system, omega, "state_space"),
            "convolution": steady_state(system, omega, "convolution")}


def _rel(x: np.ndarray, ref: np.ndarray) -> np.ndarray:
    return np.abs(x - ref) / np.abs(ref)


@pytest.mark.parametrize("omega", HEAVE_OMEGAS)
def test_sphere_heave_steady_state_equals_the_rao(hydro, heave_fit, omega):
    r = compare(hydro, heave_fit, omega, ("heave",))
    assert _rel(r["state_space"], r["truth"]).max() < RAO_TOL, r
    assert _rel(r["convolution"], r["truth"]).max() < RAO_TOL, r
    assert _rel(r["state_space"], r["fit"]).max() < FIT_TOL, r


def test_the_heave_frequencies_span_the_resonance(hydro, heave_fit):
    system = _system(hydro, heave_fit, 1.0, ("heave",))
    fd = FrequencyDomainModel.from_system(system)
    wn = fd.natural_frequency("sphere.heave")
    assert min(HEAVE_OMEGAS) < 0.5 * wn and max(HEAVE_OMEGAS) > 1.5 * wn
    peak = HEAVE_OMEGAS[int(np.argmax(np.abs(fd.rao(np.array(HEAVE_OMEGAS))[:, 0])))]
    assert abs(peak - wn) < 0.1  # the largest response of the set is next to resonance


@pytest.mark.parametrize("omega", COUPLED_OMEGAS)
def test_sphere_surge_heave_pitch_steady_state_equals_the_rao(hydro, coupled_fit, omega):
    r = compare(hydro, coupled_fit, omega, COUPLED_DOFS)
    assert _rel(r["state_space"], r["truth"]).max() < RAO_TOL, r
    assert _rel(r["convolution"], r["truth"]).max() < RAO_TOL, r
    assert _rel(r["state_space"], r["fit"]).max() < FIT_TOL, r


def test_surge_and_pitch_are_really_coupled(hydro, coupled_fit):
    """Without the surge-pitch coupling terms the pitch response would be another one: the
    coupled check above is not two uncoupled checks side by side."""
    system = _system(hydro, coupled_fit, 1.2, COUPLED_DOFS)
    fd = FrequencyDomainModel.from_system(system)
    full = fd.rao(1.2)[0]
    keep = np.eye(3, dtype=bool)
    decoupled = FrequencyDomainModel(
        dofs=fd.dofs, mass=fd.mass, stiffness=fd.stiffness, pto_damping=fd.pto_damping,
        pto_stiffness=fd.pto_stiffness, omega=fd.omega, added_mass=fd.added_mass * keep,
        radiation_damping=fd.radiation_damping * keep, excitation=fd.excitation,
        wave_direction=fd.wave_direction).rao(1.2)[0]
    assert abs(full[2] - decoupled[2]) > 0.2 * abs(full[2])


def _print_table() -> None:  # pragma: no cover
    """The report table: ``python -m tests.test_verification_rao``."""
    import floatsys

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = floatsys.read_hydro(shared_file(OES_SPHERE_OUT), rho=1000.0)
    cases = (("heave", ("heave",), HEAVE_OMEGAS), ("surge/heave/pitch", COUPLED_DOFS,
                                                    COUPLED_OMEGAS))
    print(f"{'case':18s} {'T s':>6s} {'DOF':6s} {'|X| FD':>9s} {'|X| SS':>9s} {'|X| conv':>9s} "
          f"{'err SS':>8s} {'err conv':>8s}")
    for name, dofs, omegas in cases:
        fit = floatsys.fit_radiation(data, dofs=[f"sphere.{d}" for d in dofs], tolerance=1e-5,
                                     max_order=12)
        for omega in omegas:
            r = compare(data, fit, omega, dofs)
            for i, dof in enumerate(dofs):
                tr = r["truth"][i]
                print(f"{name:18s} {2 * math.pi / omega:6.3f} {dof:6s} {abs(tr):9.5f} "
                      f"{abs(r['state_space'][i]):9.5f} {abs(r['convolution'][i]):9.5f} "
                      f"{_rel(r['state_space'][i], tr):8.1e} {_rel(r['convolution'][i], tr):8.1e}")


if __name__ == "__main__":
    _print_table()
