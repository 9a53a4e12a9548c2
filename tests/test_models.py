"""models/: the reference single- and two-body examples and WEC-Sim's RM3."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from floatsys.errors import ModelError
from floatsys.models_loader import (
    build_kwargs,
    load_model,
    make_wave,
    model_path,
    run_settings,
    with_overrides,
)
from floatsys.simulation import simulate
from tests.conftest import OES_SPHERE_OUT, RM3_OUT, shared_file


def _buoy_hydro_or_skip():
    single = load_model("single_body")
    if not single.HYDRO_PATH.exists():
        pytest.skip(f"buoy hydro data not generated yet: {single.HYDRO_PATH} (floatsys bem)")
    return None


def _stand_in_hydro():
    """The buoy's own data when present; else the OES sphere (only for static checks, which do
    not depend on the hydro data: the buoy uses the formula hydrostatics)."""
    single = load_model("single_body")
    return None if single.HYDRO_PATH.exists() else str(shared_file(OES_SPHERE_OUT))


def test_loader(tmp_path):
    assert model_path("two_body").name == "two_body.py"
    with pytest.raises(ModelError, match="single_body") as err:
        load_model("no_such_model")
    assert err.value.field == "name"
    bad = tmp_path / "nobuild.py"
    bad.write_text("X = 1\n")
    with pytest.raises(ModelError, match="build"):
        load_model(bad)
    with pytest.raises(ModelError):
        load_model(tmp_path / "missing.py")


def test_build_kwargs_keeps_given_options_and_rejects_unknown_ones():
    def build(*, wave=None, seed=None):
        return None

    def catch_all(**overrides):
        return None

    assert build_kwargs(build, {"wave": "none", "seed": None}, owner="run") == {"wave": "none"}
    with pytest.raises(ModelError, match="--hydro, --Hs") as err:
        build_kwargs(build, {"seed": 1, "hydro_path": "x.1", "Hs": 2.0}, owner="fmu",
                     flags={"hydro_path": "--hydro"})
    assert (err.value.owner, err.value.field) == ("fmu", "hydro_path")
    # a catch-all **overrides would swallow the option: rejected like a missing parameter
    with pytest.raises(ModelError, match="--wave"):
        build_kwargs(catch_all, {"wave": "none"}, owner="fmu")
    assert build_kwargs(catch_all, {"wave": None}, owner="fmu") == {}


def test_with_overrides_copies_the_defaults():
    defaults = {"tf": 60.0, "dt": 0.1, "solver": "cvodes"}
    run = with_overrides(defaults, tf=10.0, dt=None, solver="rk4")
    assert run == {"tf": 10.0, "dt": 0.1, "solver": "rk4"}
    assert defaults == {"tf": 60.0, "dt": 0.1, "solver": "cvodes"}
    assert with_overrides(None, dt=None) == {}


def test_make_wave():
    w = make_wave("regular", height=2.0, period=8.0, direction=math.pi)
    assert (w.amplitude, w.period, w.direction) == (1.0, 8.0, math.pi)
    irr = make_wave("irregular", defaults={"Hs": 2.5, "Tp": 8.0, "seed": 3})
    assert (irr.Hs, irr.Tp, irr.seed, irr.n_components) == (2.5, 8.0, 3, 300)
    assert make_wave(w) is w
    with pytest.raises(ModelError) as err:
        make_wave("regular", period=8.0)
    assert err.value.field == "height"
    with pytest.raises(ModelError):
        make_wave("storm")


def test_single_body_is_the_reference_example():
    _buoy_hydro_or_skip()
    single = load_model("single_body")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        system = single.build()
    buoy = system.body("buoy")
    assert buoy.mass == 2050.0 and buoy.S == 5.0 and buoy.displacement == 2.0
    np.testing.assert_array_equal(np.diag(buoy.inertia), [702.6, 702.6, 588.7])
    assert buoy.active_dofs == ("surge", "heave", "pitch")
    assert system.rho == 1025.0 and system.g == 9.81
    assert (system.wave.amplitude, system.wave.period, system.wave.direction) == (1.0, 8.0,
                                                                                  math.pi)
    run = run_settings(system)
    assert (run["tf"], run["dt"]) == (60.0, 0.1)
    ds = simulate(system, tf=run["tf"], dt=run["dt"], x0=run["x0"], outputs="motions")
    heave = ds["position"].sel(body="buoy", dof="heave").values
    # 8 s waves are far below the buoy's heave resonance (~3.8 rad/s): it follows the surface
    late = ds["time"].values > 40.0
    assert 0.8 < 0.5 * np.ptp(heave[late]) < 1.2


def test_two_body_plate_settles_one_metre_below():
    """Still water: the tether stretches 1 m under the plate's wet weight, the buoy sinks by
    wet weight / (rho g S), so the plate ends 1 m below the buoy's own offset."""
    two = load_model("two_body")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        system = two.build(wave="none", hydro_path=_stand_in_hydro())
    plate = system.body("plate")
    assert plate.x0[2] == -20.0
    assert plate.mass == pytest.approx(two.PLATE_WET_WEIGHT / 9.81 + 10 * 0.9 * 0.0254 * 1025)
    ds = simulate(system, tf=150.0, dt=0.1)
    late = ds["time"].values > 110.0
    buoy_heave = ds["position"].sel(body="buoy", dof="heave").values[late].mean()
    plate_heave = ds["position"].sel(body="plate", dof="heave").values[late].mean()
    elongation = ds["tether_elongation"].sel(tether="tether").values[late].mean()
    sink = two.PLATE_WET_WEIGHT / (1025.0 * 9.81 * 5.0)
    # residual oscillation after 110 s is a few mm (tether damper + plate drag)
    assert elongation == pytest.approx(1.0, abs=0.02)
    assert buoy_heave == pytest.approx(-sink, abs=0.01)
    assert plate_heave - buoy_heave == pytest.approx(-1.0, abs=0.02)
    assert ds["tether_tension"].values[late].mean() == pytest.approx(two.PLATE_WET_WEIGHT,
                                                                    rel=0.02)


def test_rm3_needs_its_hydro_path():
    rm3 = load_model("rm3")
    with pytest.raises(ModelError, match="--hydro") as err:
        rm3.build()
    assert err.value.field == "hydro_path"


def test_rm3_regular_wave():
    """WEC-Sim RM3 regular wave (H 2.5 m, T 8 s), body-to-body coupling off as in WEC-Sim:
    after the 100 s ramp its regression runs give float heave 0.9775-1.0016 m, spar
    0.1229-0.1251 m (README 3.2) and the MHKiT run a mean PTO power of about 277 kW."""
    path = shared_file(RM3_OUT)
    rm3 = load_model("rm3")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        coupled = rm3.build(hydro_path=path)
        system = rm3.build(hydro_path=path, coupling=False)
    assert system.body("float").mass == 725_834.0 and system.body("spar").mass == 886_691.0
    assert system.model().p0[system.index("parameter", "pto.damping")] == 1.2e6
    assert system.hydro.attrs.get("coupling") == "dropped"
    assert "coupling" not in coupled.hydro.attrs
    ds = simulate(system, tf=300.0, dt=0.1)
    late = ds["time"].values > 200.0
    float_amp = 0.5 * np.ptp(ds["position"].sel(body="float", dof="heave").values[late])
    spar_amp = 0.5 * np.ptp(ds["position"].sel(body="spar", dof="heave").values[late])
    assert 0.9775 * 0.99 < float_amp < 1.0016 * 1.01
    assert 0.1229 * 0.97 < spar_amp < 0.1251 * 1.03
    assert ds["pto_power"].values[late].mean() == pytest.approx(277e3, rel=0.05)
