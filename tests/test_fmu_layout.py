"""FMU variable layout and unit decomposition (no compiler needed)."""

from __future__ import annotations

import math

import pytest
from fmu_doubles import HeaveBuoy, Sig

from floatsys.errors import FMUError
from floatsys.fmu.units import parse_unit
from floatsys.fmu.variables import build_layout


@pytest.mark.parametrize(("unit", "factor", "exps"), [
    ("m", 1.0, {"m": 1}), ("m/s^2", 1.0, {"m": 1, "s": -2}), ("N s/m", 1.0, {"kg": 1, "s": -1}),
    ("N m/rad", 1.0, {"kg": 1, "m": 2, "s": -2, "rad": -1}), ("W", 1.0, {"kg": 1, "m": 2, "s": -3}),
    ("deg", math.pi / 180, {"rad": 1}), ("1", 1.0, {}), ("kN", 1e3, {"kg": 1, "m": 1, "s": -2}),
])
def test_units_decompose_into_si_base_units(unit, factor, exps):
    u = parse_unit(unit)
    assert u.factor == pytest.approx(factor) and u.exponents == exps


def test_unknown_unit_has_no_base_unit():
    assert parse_unit("furlong/s").exponents is None


def _layout(model):
    return build_layout(model, rtol=1e-7, atol=1e-9, rk4_step=0.01, method="rosenbrock")


def test_value_references_are_unique_and_blocked():
    lay = _layout(HeaveBuoy())
    vrs = [v.vr for v in lay.variables]
    assert len(set(vrs)) == len(vrs) == lay.blocks["END"]
    # a state with an output of the same name is that output; the others are local
    assert lay.by_name("Buoy.heave").causality == "output"
    assert lay.by_name("radiation.z1").causality == "local"
    assert lay.by_name("der(radiation.z1)").derivative_of == lay.by_name("radiation.z1").vr
    assert lay.naming_convention == "structured"


def test_names_outside_the_structured_convention_make_it_flat():
    model = HeaveBuoy()
    model.outputs = [*model.outputs, Sig("Buoy.heave.force_user:wind", "N", "User force")]
    assert _layout(model).naming_convention == "flat"


def test_default_outside_bounds_and_duplicate_names_are_refused():
    model = HeaveBuoy()
    model.p0 = model.p0.copy()
    model.p0[2] = -1.0  # pto.damping >= 0
    with pytest.raises(FMUError, match=r"pto\.damping"):
        _layout(model)
    model = HeaveBuoy()
    model.outputs = [*model.outputs, Sig("wave.period", "s", "clash with the parameter")]
    with pytest.raises(FMUError, match="not unique"):
        _layout(model)
