"""Misuse classes of issue 10 that are not a damaged file or a bad argument value: a wave
outside the data or beyond breaking, runs too large for the machine, unwritable outputs, file
modes, names with control characters. Each class has its tests here; the damaged-file classes
are in tests/test_hardening_corpus.py, the bad-value ones in tests/test_hardening_api.py."""

from __future__ import annotations

import math
import warnings
from typing import Any

import pytest

import floatsys
from floatsys.errors import ModelError
from floatsys.wave_checks import WaveWarning


def _buoy_system(wave: Any) -> Any:
    from floatsys.models_loader import load_model

    single = load_model("single_body")
    if not single.HYDRO_PATH.exists():
        pytest.skip(f"the example buoy's hydro data are missing: {single.HYDRO_PATH}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", UserWarning)  # data notes of the buoy files
        hydro = single.read_buoy_hydro()
    body = single.buoy_body(hydro)
    return floatsys.System([body], hydro=hydro, wave=wave, rho=single.RHO, g=single.G)


# ----------------------------------------------------------------------------- waves

@pytest.mark.parametrize("period", [1e-3, 0.1, 1e4])
def test_regular_wave_outside_the_excitation_data_is_refused(period):
    """The buoy's data span 0.02..12 rad/s: a 1 ms wave used to clamp to 12 rad/s (heave
    593 m), a 0.1 s one (62.8 rad/s) too, without a word."""
    with pytest.raises(ModelError) as err:
        _buoy_system(floatsys.RegularWave(amplitude=0.5, period=period))
    msg = str(err.value)
    assert "period" in msg and f"{period:.6g} s" in msg
    assert "0.02..12 rad/s" in msg and "0.5236..314.2 s" in msg


def test_regular_wave_period_parameter_is_bounded_by_the_data():
    """The period is an ODE parameter: simulate / sweep values are held to the same range."""
    from floatsys.simulation import simulate

    system = _buoy_system(floatsys.RegularWave(amplitude=0.5, period=8.0))
    sig = next(s for s in system.model("none").parameters if s.name == "wave.period")
    assert sig.lower == pytest.approx(2 * math.pi / 12.0, rel=1e-6)
    assert sig.upper == pytest.approx(2 * math.pi / 0.02, rel=1e-6)
    with pytest.raises(ModelError, match=r"wave.period: 0.1 s is outside"):
        simulate(system, tf=1.0, dt=0.1, solver="rk4",
                 parameters={"wave.period": 0.1})


def test_regular_wave_inside_the_data_builds_without_warnings():
    with warnings.catch_warnings():
        warnings.simplefilter("error", WaveWarning)
        _buoy_system(floatsys.RegularWave(amplitude=0.5, period=8.0))


@pytest.mark.parametrize(("wave", "limit"), [
    (dict(amplitude=10.0, period=4.0), "1/7"),  # H 20 m on L 25 m
    (dict(amplitude=2.0, period=10.0, water_depth=4.0), "0.78 d"),  # H 4 m in 4 m of water
])
def test_wave_steeper_than_breaking_warns_naming_the_limit(wave, limit):
    body = floatsys.Body(name="b", mass=1000.0, S=5.0, displacement=1.0, active_dofs=("heave",))
    with pytest.warns(WaveWarning, match=limit.replace("/", "/").replace(".", r"\.")):
        floatsys.System([body], wave=floatsys.RegularWave(**wave), rho=1025.0, g=9.81)


def test_sea_state_steeper_than_breaking_warns():
    body = floatsys.Body(name="b", mass=1000.0, S=5.0, displacement=1.0, active_dofs=("heave",))
    with pytest.warns(WaveWarning, match="Hs/L"):
        floatsys.System([body], wave=floatsys.IrregularWave(Hs=12.0, Tp=3.0), rho=1025.0,
                        g=9.81)
    with warnings.catch_warnings():
        warnings.simplefilter("error", WaveWarning)
        floatsys.System([body], wave=floatsys.IrregularWave(Hs=2.0, Tp=8.0), rho=1025.0,
                        g=9.81)
