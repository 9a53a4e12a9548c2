"""OpenFAST HydroDyn .ss read/write (floatsys.io.openfast_ss)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import IEA15_NUMERIC, IEA15_SS, shared_file
from test_irf import physical_kernel, synthetic_hydro

from floatsys.errors import HydroFileError, MissingHydroFileError
from floatsys.hydro.prony import FitWarning, fit_radiation
from floatsys.io.openfast_ss import read_ss, write_ss


@pytest.fixture(scope="module")
def fitted():
    """One fitted synthetic model (surge, heave, pitch; surge-pitch coupling) for the module."""
    p, r = physical_kernel()
    p2 = np.array([-0.5 + 0.8j, -0.5 - 0.8j, -1.2])
    r2 = np.array([4e4 + 2e4j, 4e4 - 2e4j, 0.0])
    r2[2] = -(2 * (r2[0] / p2[0]).real) * p2[2]
    pairs = {(0, 0): (p2, r2), (2, 2): (p, r), (0, 4): (p2, 0.3 * r2), (4, 4): (p2, 2.0 * r2)}
    return fit_radiation(synthetic_hydro(np.linspace(0.02, 30, 1500), pairs))


def test_round_trip(tmp_path, fitted):
    fit = fitted
    path = write_ss(fit, tmp_path / "model.ss")
    lines = path.read_text().splitlines()
    assert lines[1].split()[:6] == ["1"] * 6  # the model's DOFs (sway, roll, yaw: no states)
    assert int(lines[2].split()[0]) == fit.n_states
    back = read_ss(path, body_names=["b"])
    assert back.dofs == fit.dofs
    w = np.linspace(0.01, 8, 200)
    np.testing.assert_allclose(back.frequency_response(w), fit.frequency_response(w),
                               rtol=1e-12, atol=1e-12 * abs(fit.frequency_response(w)).max())
    # states per DOF: the states driven by each velocity
    per = [int(v) for v in lines[3].split("%")[0].split()]
    assert sum(per) == fit.n_states and per[1] == per[3] == per[5] == 0


def test_subset_written_with_disabled_dofs(tmp_path, fitted):
    heave = fitted.restrict(["b.heave"])
    path = write_ss(heave, tmp_path / "heave.ss")
    assert path.read_text().splitlines()[1].split()[:6] == ["0", "0", "1", "0", "0", "0"]
    back = read_ss(path, body_names=["b"])
    assert back.dofs == ("b.heave",)
    t = np.array([0.0, 1.0])
    np.testing.assert_allclose(back.impulse_response(t), heave.impulse_response(t))


def test_iea15_file_reads_with_lf_and_crlf(tmp_path):
    path = shared_file(IEA15_SS)
    fit = read_ss(path, body_names=["semi"])
    assert fit.n_states == 60
    assert fit.dofs[0] == "semi.surge" and len(fit.dofs) == 6
    assert fit.stable
    crlf = tmp_path / "crlf.ss"
    crlf.write_bytes(path.read_bytes().replace(b"\r\n", b"\n").replace(b"\n", b"\r\n"))
    np.testing.assert_array_equal(read_ss(crlf, body_names=["semi"]).A, fit.A)
    # restrict works on the SS_Fitting structure (companion blocks per driving DOF)
    assert fit.restrict(["semi.heave"]).n_states == 6


def _iea_hydro():
    from floatsys.io.dispatch import read_hydro

    with warnings.catch_warnings():
        # B15 and B51 of the file differ by up to ~15 % at a few frequencies (reported by
        # validate_hydro); the fit uses the symmetric part
        warnings.simplefilter("ignore")
        return read_hydro(shared_file(IEA15_NUMERIC), rho=1025.0, g=9.80665)


def test_iea15_sign_and_units_against_the_wamit_data():
    hydro = _iea_hydro()
    ss = read_ss(shared_file(IEA15_SS), body_names=[str(hydro["body"].values[0])])
    w = hydro["omega"].values
    h = ss.frequency_response(w)
    b = hydro["radiation_damping"].values
    # dimensional (rho = 1025 included) and C_ss = -C: Re H ~ +B(w) (same sign, same magnitude)
    for i in range(6):
        corr = np.corrcoef(h[:, i, i].real, b[:, i, i])[0, 1]
        assert corr > 0.95
        ratio = np.trapezoid(h[:, i, i].real, w) / np.trapezoid(b[:, i, i], w)
        assert 0.8 < ratio < 1.2


def test_iea15_impulse_response_is_minus_k_of_the_data():
    """HydroDyn's C_ss e^{At} B is -K(t): after read_ss, impulse_response ~ K from B(w)."""
    from floatsys.hydro.irf import radiation_irf

    hydro = _iea_hydro()
    ss = read_ss(shared_file(IEA15_SS), body_names=[str(hydro["body"].values[0])])
    t = np.linspace(0.0, 60.0, 601)
    k_data = radiation_irf(hydro, t).values
    k_ss = ss.impulse_response(t)
    for i in range(6):
        assert k_ss[0, i, i] > 0  # the sign: K(0) = (2/pi) int B dw > 0
        # same shape; the level near t = 0 differs by up to ~25 % (pitch) because FDI fits only
        # the band w <= 5 rad/s and K(0) depends on the damping above it
        assert np.corrcoef(k_ss[:, i, i], k_data[:, i, i])[0, 1] > 0.98
        err = np.abs(k_ss[:, i, i] - k_data[:, i, i]).max() / np.abs(k_data[:, i, i]).max()
        assert err < 0.3, (i, err)


def _rms_error(h: np.ndarray, ref: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.abs(h - ref) ** 2) / np.mean(np.abs(ref) ** 2)))


def test_iea15_our_fit_vs_hydrodyn_fit_in_the_frequency_domain():
    """Both fits against the data H = B + i w (A - A_inf): ours must be at least as close.

    SS_Fitting (FDI) spent 14 states on the surge column of this multi-column semi, whose surge
    damping is jagged (column interference), so our fit is allowed max_order=14 here.
    """
    hydro = _iea_hydro()
    body = str(hydro["body"].values[0])
    ss = read_ss(shared_file(IEA15_SS), body_names=[body])
    with pytest.warns(FitWarning, match="surge"):  # the surge kernel rings beyond order 14
        fit = fit_radiation(hydro, max_order=14)
    assert fit.is_passive and fit.stable
    w = hydro["omega"].values
    b = hydro["radiation_damping"].values
    a = hydro["added_mass"].values - hydro["added_mass_inf"].values[None]
    ref = b + 1j * w[:, None, None] * a
    h_ss = ss.frequency_response(w)
    h_ours = fit.frequency_response(w)
    for i, j in [(0, 0), (1, 1), (2, 2), (3, 3), (4, 4), (5, 5), (0, 4), (1, 3)]:
        e_ss = _rms_error(h_ss[:, i, j], ref[:, i, j])
        e_ours = _rms_error(h_ours[:, i, j], ref[:, i, j])
        assert e_ss < 0.25, (i, j, e_ss)  # the reference itself is a reasonable fit
        assert e_ours < 1.1 * e_ss, (i, j, e_ours, e_ss)


def test_read_errors_name_file_line_and_field(tmp_path, fitted):
    with pytest.raises(MissingHydroFileError):
        read_ss(tmp_path / "none.ss")
    good = write_ss(fitted, tmp_path / "m.ss").read_text().splitlines()
    cases = {
        "flags.ss": (1, "1 1 2 0 0 0 %Enabled DoFs", ":2: Enabled DoFs"),
        "count.ss": (3, "14 14 6 10 10 6", ":4: Radiation States per DoF"),
        "number.ss": (5, "1.0 abc", ":6: A row 2"),
    }
    for name, (k, text, where) in cases.items():
        lines = list(good)
        lines[k] = text
        p = tmp_path / name
        p.write_text("\n".join(lines) + "\n")
        with pytest.raises(HydroFileError, match=where):
            read_ss(p)
    short = tmp_path / "short.ss"
    short.write_text("\n".join(good[:-2]) + "\n")
    with pytest.raises(HydroFileError, match="file ends early"):
        read_ss(short)
