"""Tests of floatsys.waves: analytic Airy kinematics, dispersion, spectra, seeding, imported
elevation records, and the agreement of the CasADi and numpy paths."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from scipy.integrate import quad
from scipy.optimize import brentq

from floatsys.errors import HydroFileError, MissingHydroFileError, ModelError
from floatsys.waves import (
    ElevationSeries,
    IrregularWave,
    NoWave,
    RegularWave,
    WaveParameter,
    direction_from_beta,
    jonswap,
    pierson_moskowitz,
    spectral_moments,
    wavenumber,
)

G = 9.81
ETA_FILE = "HydroChrono/demos/sphere/eta/eta.txt"


def _rng_points(n: int = 40, seed: int = 1) -> tuple[np.ndarray, ...]:
    rng = np.random.default_rng(seed)
    return (rng.uniform(0.0, 120.0, n), rng.uniform(-30, 30, n), rng.uniform(-30, 30, n),
            rng.uniform(-8.0, 0.0, n))


def _fd(f, t: np.ndarray, h: float = 1e-4) -> np.ndarray:
    return (f(t + h) - f(t - h)) / (2 * h)


# ------------------------------------------------------------------ dispersion


def test_dispersion_matches_a_bracketed_root_over_all_depths():
    h = 1.0
    om = np.sqrt(np.logspace(-4, 2.5, 200) * G / h)  # k0 h from 1e-4 (shallow) to 300 (deep)
    k = wavenumber(om, h, G)
    ref = np.array([brentq(lambda q, o=o: q * np.tanh(q * h) - o * o / G, 1e-12, o * o / G + 10,
                           xtol=1e-300) for o in om])
    np.testing.assert_allclose(k, ref, rtol=1e-13)


def test_dispersion_known_value_h10_t8():
    # Tables (e.g. CEM, Table II-1-... h/L0 = 0.1002 -> h/L = 0.1410): L = 70.9 m
    k = wavenumber(2 * math.pi / 8.0, 10.0, G)
    assert 2 * math.pi / k == pytest.approx(70.9, abs=0.05)
    assert wavenumber(2.0, math.inf, G) == pytest.approx(4.0 / G, rel=1e-15)


# ------------------------------------------------------------------ regular waves


def test_regular_deep_water_analytic_kinematics():
    a, T, ph = 1.3, 7.0, 0.4
    wave = RegularWave(a, T, phase=ph, ramp_time=0.0)
    w = 2 * math.pi / T
    k = w * w / G
    t, x, y, z = _rng_points()
    th = w * t - k * x + ph
    e = np.exp(k * z)
    np.testing.assert_allclose(wave.elevation(t, x, y), a * np.cos(th), atol=1e-12)
    np.testing.assert_allclose(wave.elevation_rate(t, x, y), -a * w * np.sin(th), atol=1e-12)
    u = wave.velocity(t, x, y, z)
    np.testing.assert_allclose(u[:, 0], a * w * e * np.cos(th), atol=1e-12)
    np.testing.assert_allclose(u[:, 1], 0.0, atol=1e-15)
    np.testing.assert_allclose(u[:, 2], -a * w * e * np.sin(th), atol=1e-12)
    acc = wave.acceleration(t, x, y, z)
    np.testing.assert_allclose(acc[:, 0], -a * w * w * e * np.sin(th), atol=1e-12)
    np.testing.assert_allclose(acc[:, 2], -a * w * w * e * np.cos(th), atol=1e-12)


@pytest.mark.parametrize("depth", [math.inf, 12.0])
def test_regular_kinematics_are_consistent_potential_flow(depth):
    """Kinematic surface condition, continuity and irrotationality by finite differences."""
    wave = RegularWave(0.8, 6.0, direction=0.3, water_depth=depth, ramp_time=0.0)
    t, x, y, z = _rng_points(10)
    z = np.maximum(z, -depth + 1.0)
    # w(z=0) = d eta / dt
    np.testing.assert_allclose(wave.velocity(t, x, y, 0.0)[:, 2], wave.elevation_rate(t, x, y),
                               atol=1e-12)
    d = 1e-4  # central differences: error ~ (k d)^2 ~ 1e-9 of the velocity scale (~1 m/s)
    div = ((wave.velocity(t, x + d, y, z)[:, 0] - wave.velocity(t, x - d, y, z)[:, 0])
           + (wave.velocity(t, x, y + d, z)[:, 1] - wave.velocity(t, x, y - d, z)[:, 1])
           + (wave.velocity(t, x, y, z + d)[:, 2] - wave.velocity(t, x, y, z - d)[:, 2])) / (2 * d)
    np.testing.assert_allclose(div, 0.0, atol=1e-8)
    du_dz = wave.velocity(t, x, y, z + d)[:, 0] - wave.velocity(t, x, y, z - d)[:, 0]
    dw_dx = wave.velocity(t, x + d, y, z)[:, 2] - wave.velocity(t, x - d, y, z)[:, 2]
    curl_y = (du_dz - dw_dx) / (2 * d)
    np.testing.assert_allclose(curl_y, 0.0, atol=1e-8)


def test_finite_depth_velocity_profile():
    a, T, h = 1.0, 8.0, 10.0
    wave = RegularWave(a, T, water_depth=h, ramp_time=0.0)
    w, k = wave.omega, wave.wavenumber
    t = np.linspace(0, 8, 9)
    # at the crest phase (w t = 0 mod 2 pi) horizontal velocity, at the node vertical
    np.testing.assert_allclose(wave.velocity(0.0, 0.0, 0.0, 0.0)[0], a * w / math.tanh(k * h),
                               rtol=1e-13)
    np.testing.assert_allclose(wave.velocity(0.0, 0.0, 0.0, -h)[0], a * w / math.sinh(k * h),
                               rtol=1e-13)
    np.testing.assert_allclose(wave.velocity(t, 0.0, 0.0, -h)[:, 2], 0.0, atol=1e-15)
    zz = -4.0
    np.testing.assert_allclose(wave.velocity(T / 4, 0.0, 0.0, zz)[2],
                               -a * w * math.sinh(k * (zz + h)) / math.sinh(k * h), rtol=1e-13)
    # above the still-water level: the z = 0 value (no stretching); below the bed: z = -h
    np.testing.assert_array_equal(wave.velocity(t, 1.0, 0.0, 0.5), wave.velocity(t, 1.0, 0.0, 0.0))
    np.testing.assert_array_equal(wave.velocity(t, 1.0, 0.0, -h - 1),
                                  wave.velocity(t, 1.0, 0.0, -h))


def test_deep_limit_of_finite_depth():
    deep = RegularWave(1.0, 8.0, ramp_time=0.0)
    fin = RegularWave(1.0, 8.0, ramp_time=0.0, water_depth=400.0)  # e^{-2kh} ~ 1e-22
    t, x, y, z = _rng_points(20)
    np.testing.assert_allclose(fin.velocity(t, x, y, z), deep.velocity(t, x, y, z), atol=1e-13)
    # kh = 2000 would overflow cosh/sinh: the stable form stays finite
    v = RegularWave(1.0, 2.0, water_depth=2000.0).velocity(10.0, 0.0, 0.0, -1.0)
    assert np.all(np.isfinite(v))


def test_direction_plus_and_minus_x():
    t, x, y, z = _rng_points()
    plus = RegularWave(1.0, 8.0, direction=direction_from_beta(+1), ramp_time=0.0)
    minus = RegularWave(1.0, 8.0, direction=direction_from_beta(-1), ramp_time=0.0)
    np.testing.assert_allclose(minus.elevation(t, x, y), plus.elevation(t, -x, y), atol=1e-12)
    up, um = plus.velocity(t, x, y, z), minus.velocity(t, -x, y, z)
    np.testing.assert_allclose(um[:, 0], -up[:, 0], atol=1e-12)
    np.testing.assert_allclose(um[:, 2], up[:, 2], atol=1e-12)
    # a crest moves towards +x for direction 0 and -x for pi: eta(t, c t) constant
    c = plus.omega / plus.wavenumber
    np.testing.assert_allclose(plus.elevation(t, c * t), plus.elevation(0.0, 0.0), atol=1e-10)
    np.testing.assert_allclose(minus.elevation(t, -c * t), 1.0, atol=1e-10)
    towards_y = RegularWave(1.0, 8.0, direction=math.pi / 2, ramp_time=0.0)
    np.testing.assert_allclose(towards_y.elevation(t, x, y), plus.elevation(t, y, x), atol=1e-12)
    with pytest.raises(ModelError) as err:
        direction_from_beta(0)
    assert err.value.field == "beta"


def test_ramp():
    wave = RegularWave(1.0, 8.0)
    assert wave.ramp_time == 24.0  # default: 3 periods
    tr = wave.ramp_time
    np.testing.assert_array_equal(wave.ramp([-5.0, 0.0, tr, tr + 7.0]), [0.0, 0.0, 1.0, 1.0])
    assert wave.ramp(tr / 2) == pytest.approx(0.5, abs=1e-15)
    assert wave.elevation(0.0) == 0.0
    assert np.all(np.diff(wave.ramp(np.linspace(0, tr, 101))) > 0)
    # the time derivatives include the ramp: they match finite differences during the ramp
    t = np.linspace(0.5, tr + 3, 23)
    np.testing.assert_allclose(wave.elevation_rate(t), _fd(wave.elevation, t), atol=1e-7)
    np.testing.assert_allclose(wave.acceleration(t, 3.0, 0.0, -2.0),
                               _fd(lambda s: wave.velocity(s, 3.0, 0.0, -2.0), t), atol=1e-7)
    # C1 at both ends: the slope vanishes linearly, pi^2 d / (2 Tr^2) at a distance d inside
    d = 1e-3
    slope = _fd(wave.ramp, np.array([d, tr - d, tr + d, -d]), 1e-4)
    np.testing.assert_allclose(slope, [math.pi**2 * d / (2 * tr**2)] * 2 + [0.0, 0.0], rtol=1e-4,
                               atol=1e-12)
    no_ramp = RegularWave(1.0, 8.0, ramp_time=0.0)
    assert no_ramp.elevation(0.0) == pytest.approx(1.0)


# ------------------------------------------------------------------ spectra


@pytest.mark.parametrize("gamma", [1.0, 2.0, 3.3, 7.0])
def test_jonswap_normalisation_and_peak(gamma):
    hs, tp = 2.5, 8.0
    wp = 2 * math.pi / tp
    m0 = quad(lambda w: float(jonswap(w, hs, tp, gamma)), 0.0, np.inf, points=None,
              epsabs=0, epsrel=1e-12, limit=400)[0]
    assert 4 * math.sqrt(m0) == pytest.approx(hs, rel=1e-9)
    w = np.linspace(0.5 * wp, 2 * wp, 300001)
    peak = w[np.argmax(jonswap(w, hs, tp, gamma))]
    assert peak == pytest.approx(wp, abs=w[1] - w[0])


def test_pierson_moskowitz():
    hs, tp = 2.0, 10.0
    w = np.linspace(0.0, 6.0, 200001)
    s = pierson_moskowitz(w, hs, tp)
    assert s[0] == 0.0
    m = spectral_moments(w, s, orders=(0, 1))
    wp = 2 * math.pi / tp
    tail = 1.25 * (wp / w[-1]) ** 4  # m0 above w[-1] over m0: the w^-5 tail integrated
    assert 4 * math.sqrt(m[0]) == pytest.approx(hs * math.sqrt(1 - tail), rel=1e-6)
    # PM: m_n = A/4 B^((n-4)/4) Gamma(1 - n/4) with S = A w^-5 exp(-B w^-4), so
    # Tp / Tm01 = (5/4)^(1/4) Gamma(3/4) = 1.2957; the m1 tail above w_c is A / (3 w_c^3)
    tail1 = (4 / 3) * 1.25**0.75 * (wp / w[-1]) ** 3 / math.gamma(0.75)
    tm01 = 2 * math.pi * m[0] / m[1]
    assert tp / tm01 == pytest.approx(1.25**0.25 * math.gamma(0.75) * (1 - tail1) / (1 - tail),
                                      rel=1e-5)
    np.testing.assert_allclose(jonswap(w, hs, tp, 1.0), s, rtol=1e-14)
    assert w[np.argmax(s)] == pytest.approx(wp, abs=w[1] - w[0])


def test_spectra_accept_casadi():
    hs, tp = ca.SX.sym("hs"), ca.SX.sym("tp")
    f = ca.Function("f", [hs, tp], [jonswap(ca.DM([0.5, 0.8, 1.2]), hs, tp, 3.3)])
    np.testing.assert_allclose(np.array(f(2.0, 8.0)).ravel(),
                               jonswap(np.array([0.5, 0.8, 1.2]), 2.0, 8.0, 3.3), rtol=1e-14)


# ------------------------------------------------------------------ irregular waves


def test_irregular_seeded_reproducible():
    a = IrregularWave(2.0, 8.0, seed=3).components()
    b = IrregularWave(2.0, 8.0, seed=3).components()
    c = IrregularWave(2.0, 8.0, seed=4).components()
    for u, v in zip(a, b, strict=True):
        np.testing.assert_array_equal(u, v)
    assert not np.allclose(a.phase, c.phase)
    assert not np.allclose(a.omega, c.omega)
    assert a.omega.size == 300
    # one component per bin, frequencies not equally spaced (no repetition period)
    wave = IrregularWave(2.0, 8.0)
    edges = np.linspace(wave.omega_min, wave.omega_max, 301)
    assert np.all((a.omega >= edges[:-1]) & (a.omega < edges[1:]))
    assert np.std(np.diff(a.omega)) > 0.1 * np.mean(np.diff(a.omega))


@pytest.mark.parametrize("spectrum", ["pm", "jonswap"])
def test_irregular_hs_from_components(spectrum):
    hs, tp = 2.5, 8.0
    wave = IrregularWave(hs, tp, spectrum=spectrum)
    c = wave.components()
    # the band holds all of m0 but the tail above 5 wp: 5/(4 * 5^4) = 0.2 % of m0 (PM shape)
    band = quad(lambda w: float(jonswap(w, hs, tp, wave._gamma())), wave.omega_min,
                wave.omega_max, epsrel=1e-10, limit=400)[0]
    assert band / (hs**2 / 16) == pytest.approx(1.0, abs=2.1e-3)
    # 300 stratified samples of a smooth density: a fraction of a percent on m0
    assert c.spectral_moment(0) == pytest.approx(band, rel=5e-3)
    assert c.significant_height() == pytest.approx(hs, rel=4e-3)


def test_irregular_hs_from_a_long_record():
    hs, tp = 2.0, 8.0
    wave = IrregularWave(hs, tp, spectrum="pm", seed=11)
    t = np.arange(wave.ramp_time, wave.ramp_time + 3600.0, 0.25)
    eta = wave.elevation(t)
    # With fixed amplitudes the time-averaged variance differs from sum a^2/2 only by cross terms
    # a_i a_j / (|w_i - w_j| T); with T dw ~ 40 for neighbouring bins and random phases these add
    # to ~1 % of m0, i.e. ~0.5 % on Hs; 2 % leaves a margin for the seed.
    assert 4 * np.std(eta) == pytest.approx(wave.components().significant_height(), rel=0.02)
    assert 4 * np.std(eta) == pytest.approx(hs, rel=0.02)
    assert abs(np.mean(eta)) < 0.02 * hs


def test_irregular_user_spectrum():
    hs, tp = 1.5, 9.0
    table_w = np.linspace(0.2, 4.0, 400)
    wave = IrregularWave.from_spectrum(table_w, pierson_moskowitz(table_w, hs, tp), seed=2)
    assert wave.Hs is None
    c = wave.components()
    assert c.significant_height() == pytest.approx(hs, rel=5e-3)
    assert wave.ramp_time == pytest.approx(3 * tp, rel=0.02)  # 3 periods of the discrete peak
    assert [p.name for p in wave.parameters()] == ["wave.scale"]
    fn = IrregularWave(spectrum=lambda w: pierson_moskowitz(w, hs, tp), omega_min=0.2,
                       omega_max=4.0, seed=2)
    # same seed and band: the table only adds its linear-interpolation error (spacing 0.01 rad/s)
    np.testing.assert_allclose(fn.components().amplitude, c.amplitude, rtol=0,
                               atol=2e-3 * c.amplitude.max())


def test_irregular_spreading():
    wave = IrregularWave(2.0, 8.0, spreading=10.0, direction=0.5, n_components=2000)
    d = wave.components().direction - 0.5
    density = lambda th: math.cos(th / 2) ** 20  # noqa: E731  cos^(2s)(theta/2), s = 10
    norm = quad(density, -math.pi, math.pi)[0]
    sigma = math.sqrt(quad(lambda th: th * th * density(th), -math.pi, math.pi)[0] / norm)
    # 2000 draws: standard errors sigma/sqrt(2000) = 2.2 % of sigma on the mean, 1.6 % on the std
    assert abs(np.mean(d)) < 4 * sigma / math.sqrt(2000)
    assert np.std(d) == pytest.approx(sigma, rel=0.065)
    assert np.all(np.abs(d) <= math.pi)
    assert IrregularWave(2.0, 8.0, spreading=10.0).components().direction.std() > 0


# ------------------------------------------------------------------ elevation series


@pytest.mark.parametrize("n", [101, 100])
def test_elevation_series_reproduces_samples(n):
    rng = np.random.default_rng(5)
    t = 3.7 + 0.2 * np.arange(n)
    eta = rng.normal(0.1, 0.5, n)
    wave = ElevationSeries(t, eta)
    assert wave.components().omega.size == n // 2
    np.testing.assert_allclose(wave.elevation(t) + wave.mean_level, eta, atol=1e-10)
    # periodic extension with period N dt
    np.testing.assert_allclose(wave.elevation(t + wave.repeat_period), wave.elevation(t),
                               atol=1e-10)
    # time derivative is that of the trigonometric interpolant
    tm = t[3:-3] + 0.05
    np.testing.assert_allclose(wave.elevation_rate(tm), _fd(wave.elevation, tm, 1e-5), atol=1e-4)


def test_elevation_series_of_a_regular_wave_has_its_kinematics():
    # a record of exactly 10 periods of a regular wave reproduces that wave's velocity field
    reg = RegularWave(0.7, 8.0, phase=0.3, ramp_time=0.0, water_depth=20.0)
    t = np.arange(0, 80.0, 0.1)
    series = ElevationSeries(t, reg.elevation(t), water_depth=20.0)
    tt, x, y, z = _rng_points(15)
    np.testing.assert_allclose(series.velocity(tt, x, y, z), reg.velocity(tt, x, y, z),
                               atol=1e-10)


def test_elevation_series_reads_hydrochrono_eta(shared):
    path = shared(ETA_FILE)
    wave = ElevationSeries.from_file(path)
    assert wave.time.size == 40001
    assert wave.dt == pytest.approx(0.015, rel=1e-12)
    idx = np.random.default_rng(0).choice(wave.time.size, 200, replace=False)
    np.testing.assert_allclose(wave.elevation(wave.time[idx]) + wave.mean_level, wave.eta[idx],
                               atol=1e-10)
    assert 4 * np.std(wave.eta) == pytest.approx(1.96, abs=0.005)  # data README: 4 sigma = 1.96


def test_elevation_file_errors(tmp_path):
    with pytest.raises(MissingHydroFileError):
        ElevationSeries.from_file(tmp_path / "none.txt")
    cases = {
        "t : eta\n0 : 0\n0.1 : 1\n0.2 : x\n": (4, "eta"),
        "0 0\n0.1 1 2\n": (2, "eta"),
        "# c\n0 0\n0.1 1\n0.1 2\n": (4, "time"),
        "0 0\n0.1 nan\n": (2, "eta"),
    }
    for i, (text, (line, field)) in enumerate(cases.items()):
        p = tmp_path / f"bad{i}.txt"
        p.write_text(text)
        with pytest.raises(HydroFileError) as err:
            ElevationSeries.from_file(p)
        assert (err.value.line, err.value.field, err.value.file) == (line, field, str(p)), text
    p = tmp_path / "uneven.txt"
    p.write_text("0 0\n0.1 1\n0.25 2\n0.3 0\n")
    with pytest.raises(HydroFileError) as err:
        ElevationSeries.from_file(p)
    assert err.value.field == "time"


# ------------------------------------------------------------------ still water


def test_no_wave():
    wave = NoWave()
    t, x, y, z = _rng_points(5)
    assert np.all(wave.elevation(t, x, y) == 0) and wave.elevation(t).shape == (5,)
    assert np.all(wave.velocity(t, x, y, z) == 0) and wave.velocity(t, x, y, z).shape == (5, 3)
    assert np.all(wave.acceleration(t, x, y, z) == 0)
    assert wave.parameters() == []
    s = wave.symbolic({})
    ts = ca.SX.sym("t")
    assert float(ca.Function("f", [ts], [s.elevation(ts)])(3.0)) == 0.0
    assert ca.Function("f", [ts], [s.velocity(ts, 0, 0, -1)])(3.0).shape == (3, 1)


# ------------------------------------------------------------------ symbolic == numeric


def _symbolic_functions(wave, params=None, sym=ca.SX):
    t, x, y, z = (sym.sym(n) for n in "txyz")
    names = sorted((params or {}).keys())
    psyms = {n: sym.sym(n) for n in names}
    s = wave.symbolic(psyms)
    out = ca.vertcat(s.elevation(t, x, y), s.elevation_rate(t, x, y), s.velocity(t, x, y, z),
                     s.acceleration(t, x, y, z), s.ramp(t))
    f = ca.Function("f", [t, x, y, z, *psyms.values()], [out])
    return f, [params[n] for n in names]


def _numeric_stack(wave, t, x, y, z):
    return np.column_stack([wave.elevation(t, x, y), wave.elevation_rate(t, x, y),
                            wave.velocity(t, x, y, z), wave.acceleration(t, x, y, z),
                            wave.ramp(t)])


def _rel_close(a, b, tol=1e-12):
    scale = np.max(np.abs(b), axis=0) + 1e-300
    np.testing.assert_array_less(np.max(np.abs(a - b), axis=0) / scale, tol)


WAVES = [
    RegularWave(1.2, 7.5, direction=0.4, phase=0.2),
    RegularWave(1.2, 7.5, direction=math.pi, water_depth=15.0),
    IrregularWave(2.0, 8.0, spectrum="pm", n_components=60),
    IrregularWave(2.0, 8.0, gamma=3.3, water_depth=30.0, n_components=60, spreading=5.0),
    IrregularWave.from_spectrum(np.linspace(0.3, 3, 50), np.linspace(0.3, 3, 50) ** -3 * 0.1,
                                n_components=40),
    ElevationSeries(np.arange(64) * 0.5, np.sin(np.arange(64) * 0.37) + 0.1, water_depth=25.0),
]


@pytest.mark.parametrize("wave", WAVES, ids=lambda w: type(w).__name__)
def test_symbolic_equals_numeric_at_defaults(wave):
    t, x, y, z = _rng_points(25)
    t[:3] = [0.0, 1.0, 200.0]  # before, within and after the ramp
    f, _ = _symbolic_functions(wave)
    sym = np.column_stack([np.array(f(*p)).ravel() for p in zip(t, x, y, z, strict=True)]).T
    _rel_close(sym, _numeric_stack(wave, t, x, y, z))
    c, sc = wave.components(), wave.symbolic().components()
    for name in c._fields:
        np.testing.assert_allclose(np.array(ca.evalf(getattr(sc, name))).ravel(),
                                   getattr(c, name), rtol=1e-14, atol=1e-300)


@pytest.mark.parametrize(("depth", "sym"), [(math.inf, ca.SX), (15.0, ca.SX), (15.0, ca.MX)])
def test_symbolic_regular_period_is_a_parameter(depth, sym):
    base = RegularWave(1.0, 8.0, water_depth=depth)
    params = {"wave.period": 11.0, "wave.amplitude": 0.6, "wave.direction": 2.0}
    f, pv = _symbolic_functions(base, params, sym)
    ref = RegularWave(0.6, 11.0, direction=2.0, water_depth=depth, ramp_time=base.ramp_time)
    t, x, y, z = _rng_points(10)
    sym = np.vstack([np.array(f(*p, *pv)).ravel() for p in zip(t, x, y, z, strict=True)])
    _rel_close(sym, _numeric_stack(ref, t, x, y, z))


@pytest.mark.parametrize("sym", [ca.SX, ca.MX])
def test_symbolic_irregular_hs_tp_are_parameters(sym):
    base = IrregularWave(2.0, 8.0, n_components=80, water_depth=40.0)
    p = {p.name: p for p in base.parameters()}
    assert p["wave.Tp"].lower <= 9.5 <= p["wave.Tp"].upper
    f, pv = _symbolic_functions(base, {"wave.Hs": 3.0, "wave.Tp": 9.5}, sym)
    ref = IrregularWave(3.0, 9.5, n_components=80, water_depth=40.0, omega_min=base.omega_min,
                        omega_max=base.omega_max, ramp_time=base.ramp_time)
    t, x, y, z = _rng_points(10)
    sym = np.vstack([np.array(f(*q, *pv)).ravel() for q in zip(t, x, y, z, strict=True)])
    _rel_close(sym, _numeric_stack(ref, t, x, y, z))


def test_symbolic_derivatives():
    """CasADi derivatives: d eta/dt is elevation_rate; d eta/dT matches a finite difference."""
    wave = RegularWave(1.0, 8.0, water_depth=12.0)
    t, period = ca.SX.sym("t"), ca.SX.sym("T")
    s = wave.symbolic({"wave.period": period})
    eta = s.elevation(t, 5.0, 0.0)
    f = ca.Function("f", [t, period], [ca.jacobian(eta, t), ca.jacobian(eta, period)])
    for tv in (3.0, 10.0, 30.0):
        dt, dT = (float(v) for v in f(tv, 8.0))
        assert dt == pytest.approx(float(wave.elevation_rate(tv, 5.0)), rel=1e-12)

        def eta_of(T, tv=tv):
            return float(RegularWave(1.0, T, water_depth=12.0, ramp_time=24.0).elevation(tv, 5.0))

        assert dT == pytest.approx((eta_of(8.0 + 1e-6) - eta_of(8.0 - 1e-6)) / 2e-6, rel=1e-6)


def test_parameters():
    reg = RegularWave(1.0, 8.0).parameters()
    assert [p.name for p in reg] == ["wave.amplitude", "wave.period", "wave.direction"]
    assert all(isinstance(p, WaveParameter) for p in reg)
    assert [(p.value, p.unit) for p in reg] == [(1.0, "m"), (8.0, "s"), (0.0, "rad")]
    irr = IrregularWave(2.0, 8.0).parameters()
    assert [(p.name, p.unit) for p in irr] == [("wave.Hs", "m"), ("wave.Tp", "s")]
    # default band [0.4, 5] wp keeps [0.6, 3] wp covered for Tp in [0.6, 1.5] Tp0
    assert (irr[1].lower, irr[1].upper) == pytest.approx((0.6 * 8.0, 1.5 * 8.0))
    series = ElevationSeries([0.0, 1.0, 2.0], [0.0, 1.0, 0.0]).parameters()
    assert [p.name for p in series] == ["wave.scale"]
    with pytest.raises(ModelError) as err:
        RegularWave(1.0, 8.0).symbolic({"wave.Hs": 1.0})
    assert err.value.field == "wave.Hs"


# ------------------------------------------------------------------ bad values


@pytest.mark.parametrize(
    ("make", "field"),
    [
        (lambda: RegularWave(-1.0, 8.0), "amplitude"),
        (lambda: RegularWave(1.0, 0.0), "period"),
        (lambda: RegularWave(1.0, float("nan")), "period"),
        (lambda: RegularWave(1.0, 8.0, direction=float("inf")), "direction"),
        (lambda: RegularWave(1.0, 8.0, ramp_time=-1.0), "ramp_time"),
        (lambda: RegularWave(1.0, 8.0, water_depth=0.0), "water_depth"),
        (lambda: RegularWave("1", 8.0), "amplitude"),
        (lambda: RegularWave(1.0, 8.0, g=-9.81), "g"),
        (lambda: IrregularWave(0.0, 8.0), "Hs"),
        (lambda: IrregularWave(2.0, -8.0), "Tp"),
        (lambda: IrregularWave(2.0, None), "Tp"),
        (lambda: IrregularWave(2.0, 8.0, gamma=0.5), "gamma"),
        (lambda: IrregularWave(2.0, 8.0, n_components=0), "n_components"),
        (lambda: IrregularWave(2.0, 8.0, n_components=2.5), "n_components"),
        (lambda: IrregularWave(2.0, 8.0, spectrum="bretschneider"), "spectrum"),
        (lambda: IrregularWave(2.0, 8.0, omega_min=2.0, omega_max=1.0), "omega_max"),
        (lambda: IrregularWave(2.0, 8.0, seed=-1), "seed"),
        (lambda: IrregularWave(2.0, 8.0, spreading=0.0), "spreading"),
        (lambda: IrregularWave(spectrum=lambda w: -w, omega_min=0.1, omega_max=2.0), "spectrum"),
        (lambda: IrregularWave(spectrum=lambda w: w, omega_max=2.0), "omega_min"),
        (lambda: IrregularWave(2.0, spectrum=lambda w: w, omega_min=0.1, omega_max=2.0), "Hs"),
        (lambda: IrregularWave.from_spectrum([1.0, 0.5], [1.0, 1.0]), "omega"),
        (lambda: IrregularWave.from_spectrum([0.5, 1.0], [1.0, np.nan]), "spectrum"),
        (lambda: ElevationSeries([0.0, 1.0], [0.0]), "eta"),
        (lambda: ElevationSeries([0.0, 1.0, 2.0], [0.0, np.inf, 0.0]), "eta"),
        (lambda: ElevationSeries([0.0, 1.0, 3.0], [0.0, 1.0, 0.0]), "time"),
        (lambda: ElevationSeries([1.0, 0.0], [0.0, 1.0]), "time"),
        (lambda: jonswap(1.0, 2.0, 8.0, gamma=0.9), "gamma"),
        (lambda: wavenumber(1.0, -5.0), "water_depth"),
    ],
)
def test_bad_values_raise_model_error(make, field):
    with pytest.raises(ModelError) as err:
        make()
    assert err.value.owner == "wave"
    assert err.value.field == field
    assert isinstance(err.value, ValueError)


def test_waves_pickle_for_parallel_sweeps():
    import pickle

    for wave in (RegularWave(1.0, 8.0), IrregularWave(2.0, 8.0, n_components=30),
                 IrregularWave.from_spectrum([0.3, 1.0, 2.0], [0.0, 1.0, 0.0], n_components=10),
                 ElevationSeries([0.0, 0.5, 1.0, 1.5], [0.0, 1.0, 0.5, -0.2]), NoWave()):
        wave.components()  # fill the caches first: they must travel too
        copy = pickle.loads(pickle.dumps(wave))
        t = [3.0, 40.0]
        np.testing.assert_array_equal(copy.elevation(t, 2.0), wave.elevation(t, 2.0))


def test_from_spectrum_leaves_the_callers_arrays_writable():
    w, s = np.linspace(0.3, 2.0, 20), np.ones(20)
    IrregularWave.from_spectrum(w, s)
    w[0], s[0] = 0.2, 2.0  # would raise if the wave had frozen the caller's arrays
    with pytest.raises(ModelError) as err:
        pierson_moskowitz(w, 2.0, -1.0)
    assert err.value.field == "Tp"


def test_regular_wave_matches_wec_sim_rm3_elevation(shared):
    """WEC-Sim's RM3 run (H = 2.5 m, T = 8 s, 100 s cosine ramp) printed its wave elevation."""
    from scipy.io import loadmat

    path = shared("MHKiT-Python/examples/data/wave/RM3_matlabWorkspace_structure.mat")
    out = loadmat(path, squeeze_me=True, struct_as_record=False)["output"]
    t, eta = np.asarray(out.wave.time, dtype=float), np.asarray(out.wave.elevation, dtype=float)
    wave = RegularWave(1.25, 8.0, ramp_time=100.0)
    # both are double-precision evaluations of the same closed form: rounding only
    np.testing.assert_allclose(wave.elevation(t), eta, rtol=0, atol=1e-12)


def test_elevation_series_band_limit():
    t = np.arange(200) * 0.1  # record of 20 s: harmonics of 2 pi / 20 rad/s
    w0 = 2 * math.pi / 20.0
    low = 0.5 * np.cos(3 * w0 * t + 0.2) + 0.3 * np.sin(8 * w0 * t)
    high = 0.05 * np.cos(60 * w0 * t - 1.0)  # 18.8 rad/s
    full = ElevationSeries(t, low + high)
    cut = ElevationSeries(t, low + high, omega_max=10.0)
    assert full.components().omega.size == 100
    c = cut.components()
    assert c.omega.size == 31 and c.omega.max() <= 10.0  # j w0 <= 10 rad/s: j = 1..31
    np.testing.assert_allclose(c.omega[c.amplitude > 1e-12], [3 * w0, 8 * w0], rtol=1e-14)
    np.testing.assert_allclose(cut.elevation(t), low, atol=1e-12)
    np.testing.assert_allclose(full.elevation(t), low + high, atol=1e-12)
    with pytest.raises(ModelError) as err:
        ElevationSeries(t, low, omega_max=0.0)
    assert err.value.field == "omega_max"
