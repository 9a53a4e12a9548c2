"""Body: mass matrix, validation (errors name the body and the field), from_hydro."""

from __future__ import annotations

import numpy as np
import pytest

from floatsys.bodies import Body
from floatsys.errors import ModelError
from floatsys.hydro.data import make_hydro

BUOY = dict(mass=2050.0, inertia=np.diag([702.6, 702.6, 588.7]), xG=(0.0, 0.0, -0.38),
            xB=(0.0, 0.0, -0.22), S=5.0, S11=1.92, S22=1.92, displacement=2.0)


def test_mass_matrix_reference_buoy_hand_values():
    m = Body("buoy", **BUOY).mass_matrix()
    # m zG couples surge-pitch and sway-roll; parallel axis adds m zG^2 to roll and pitch
    expected = np.zeros((6, 6))
    expected[:3, :3] = 2050.0 * np.eye(3)
    expected[0, 4] = expected[4, 0] = 2050.0 * -0.38  # M15 = m zG
    expected[1, 3] = expected[3, 1] = -2050.0 * -0.38  # M24 = -m zG
    expected[3, 3] = 702.6 + 2050.0 * 0.38**2
    expected[4, 4] = 702.6 + 2050.0 * 0.38**2
    expected[5, 5] = 588.7
    np.testing.assert_allclose(m, expected, rtol=1e-14, atol=1e-9)


def test_mass_matrix_gives_the_rigid_body_kinetic_energy():
    rng = np.random.default_rng(3)
    a = rng.normal(size=(3, 3))
    inertia = a @ a.T + 3 * np.eye(3)
    xg = np.array([0.3, -0.7, 1.1])
    body = Body("b", mass=7.5, inertia=inertia, xG=xg)
    for _ in range(5):
        v, w = rng.normal(size=3), rng.normal(size=3)
        v_g = v + np.cross(w, xg)  # velocity of the CG
        energy = 0.5 * 7.5 * v_g @ v_g + 0.5 * w @ inertia @ w
        xi = np.concatenate([v, w])
        assert 0.5 * xi @ body.mass_matrix() @ xi == pytest.approx(energy, rel=1e-12)


@pytest.mark.parametrize(
    ("kw", "field"),
    [
        (dict(mass=0.0), "mass"),
        (dict(mass=-1.0), "mass"),
        (dict(mass=float("nan")), "mass"),
        (dict(inertia=[[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "inertia"),
        (dict(inertia=np.diag([1.0, -1.0, 1.0])), "inertia"),
        (dict(inertia=np.eye(2)), "inertia"),
        (dict(active_dofs=("heave", "bob")), "active_dofs"),
        (dict(active_dofs=("heave", "heave")), "active_dofs"),
        (dict(xG=(0.0, 1.0)), "xG"),
        (dict(x0=(0.0, 0.0, float("inf"))), "x0"),
        (dict(drag_area=(1.0, -1.0, 0.0)), "drag_area"),
        (dict(wind_area=(1.0, 1.0, -0.1)), "wind_area"),
        (dict(S=-5.0), "S"),
        (dict(displacement=-1.0), "displacement"),
        (dict(added_mass_inf=np.eye(3)), "added_mass_inf"),
        (dict(added_mass_inf=np.full((6, 6), np.nan)), "added_mass_inf"),
        (dict(hydrostatics="both"), "hydrostatics"),
        (dict(hydrostatics="matrix"), "hydrostatics"),
        (dict(active_dofs=3), "active_dofs"),
        (dict(fixed="no"), "fixed"),
        (dict(fixed=2), "fixed"),
        (dict(drag_in_still_water="no"), "drag_in_still_water"),
        (dict(drag_in_still_water=2.0), "drag_in_still_water"),
    ],
)
def test_validation_names_body_and_field(kw, field):
    args = {**BUOY, **kw}
    with pytest.raises(ModelError) as err:
        Body("buoy", **args)
    assert err.value.owner == "buoy"
    assert err.value.field == field
    assert str(err.value).startswith(f"buoy.{field}: ")
    assert isinstance(err.value, ValueError)


@pytest.mark.parametrize("name", ["", "my.buoy", "a b"])
def test_bad_names(name):
    with pytest.raises(ModelError) as err:
        Body(name, mass=1.0, active_dofs=("heave",))
    assert err.value.field == "name"


def test_inertia_needed_only_for_rotations():
    body = Body("float", mass=10.0, active_dofs=("heave",))
    assert body.free_dofs == ("heave",)
    with pytest.raises(ModelError, match="inertia"):
        Body("float", mass=10.0, active_dofs=("heave", "pitch"))


def test_dofs_ordered_and_fixed_bodies_have_none():
    body = Body("b", mass=1.0, inertia=np.eye(3), active_dofs=("pitch", "surge", "heave"))
    assert body.active_dofs == ("surge", "heave", "pitch")
    fixed = Body("g", mass=1.0, inertia=np.eye(3), fixed=True)
    assert fixed.free_dofs == ()
    # numpy booleans and the integers 0 / 1 are flags too
    assert Body("g", mass=1.0, inertia=np.eye(3), fixed=np.bool_(True)).fixed is True
    assert Body("g", mass=1.0, inertia=np.eye(3), drag_in_still_water=0).drag_in_still_water \
        is False


def test_default_hydrostatics_mode():
    assert Body("a", mass=1.0, active_dofs=("heave",)).hydrostatics == "formula"
    assert Body("a", mass=1.0, active_dofs=("heave",), hydro_body="body1").hydrostatics == "matrix"


def _one_body_hydro(name: str = "body1") -> object:
    n_w = 3
    a_inf = np.diag([1.0, 2.0, 3.0, 4.0, 5.0, 6.0]) * 1e3
    return make_hydro(
        body_names=[name], omega=np.array([0.5, 1.0, 2.0]),
        added_mass=np.broadcast_to(a_inf, (n_w, 6, 6)).copy(),
        radiation_damping=np.zeros((n_w, 6, 6)), added_mass_inf=a_inf,
        excitation_force=np.zeros((n_w, 1, 6), complex), wave_direction=np.array([0.0]),
        hydrostatic_stiffness=np.zeros((6, 6)), rho=1000.0, g=9.81, water_depth=np.inf,
        source="test", body_origin=np.array([[1.0, 2.0, -3.0]]),
        displaced_volume=np.array([4.0]), center_of_buoyancy=np.array([[0.0, 0.0, -0.5]]),
    )


def test_from_hydro_takes_the_data():
    hydro = _one_body_hydro()
    body = Body.from_hydro(hydro, "body1", name="float", mass="equilibrium",
                           active_dofs=("heave",))
    assert body.name == "float" and body.hydro_body == "body1"
    assert body.hydrostatics == "matrix"
    assert body.mass == pytest.approx(4000.0)
    np.testing.assert_allclose(body.added_mass_inf, hydro["added_mass_inf"].values)
    np.testing.assert_allclose(body.x0, [1.0, 2.0, -3.0])
    np.testing.assert_allclose(body.xB, [0.0, 0.0, -0.5])
    override = Body.from_hydro(hydro, "body1", mass=1.0, x0=(0, 0, 0), active_dofs=("heave",))
    np.testing.assert_allclose(override.x0, 0.0)


def test_from_hydro_unknown_body():
    with pytest.raises(ModelError) as err:
        Body.from_hydro(_one_body_hydro(), "body2", mass=1.0)
    assert err.value.field == "hydro_body"
