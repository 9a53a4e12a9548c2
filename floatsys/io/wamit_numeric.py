"""Reader of the WAMIT numeric output set: ``.1`` (radiation), ``.3`` (excitation),
``.3fk`` / ``.3sc`` (its Froude-Krylov and scattering parts, when present) and ``.hst``
(hydrostatics).

Row layouts (WAMIT manual ch. 4), values nondimensional:

``.1``
    ``PER I J Abar Bbar``; PER = -1 is the zero-frequency limit and PER = 0 the
    infinite-frequency limit, whose rows may omit Bbar.
``.3``, ``.3fk``, ``.3sc``
    ``PER BETA I Mod Pha Re Im`` (BETA in degrees). Re and Im are used; Mod is only checked
    against them and Pha is ignored (BEMIO-made files print it in radians).
``.hst``
    ``I J Cbar``.

Every file may start with one text header line; LF, CRLF or both are accepted; pairs or DOFs
not listed are zero. Exception, the ``.hst`` as WAMIT writes it lists every pair
``I, J = 1..6N``, zeros included: a ``.hst`` with one complete row (all ``J = 1..6 ceil(max
index / 6)`` for some ``I``) is taken to be such a full listing and must then hold every pair,
for as many bodies as the ``.1`` file; a missing pair is a truncated file (the error), not a
zero. A sparse ``.hst`` (no complete row: only the non-zero pairs, as hand- or tool-made files
list them) keeps the zero default.

PER > 0 is the period in seconds. Limit rows (PER <= 0) in excitation files are ignored. The
number of bodies is ceil(max DOF index / 6).

Mapping: ``.3`` (the whole diffraction-problem force) -> ``excitation_force``; ``.3fk`` ->
``froude_krylov_force``; ``.3sc`` (scattering) -> ``diffraction_force``, as in Capytaine where
excitation = Froude-Krylov + diffraction.

The numeric files state neither rho, g, ULEN, water depth nor body names. When a WAMIT
``.out`` with the same stem lies beside them (``stem.out`` or ``stem.out.wamit``) its header
provides g, ULEN, depth, density (when printed), body names, origins, volumes and centres;
otherwise L = 1, depth = inf (deep water, recorded in attrs), bodies named after the file
stem (``buoy.1`` -> ``buoy``; several bodies ``buoy_1``, ``buoy_2``, ...), origins 0, and rho
and g must come from the caller.
"""

from __future__ import annotations

from dataclasses import dataclass
from os import PathLike
from pathlib import Path

import numpy as np
import xarray as xr

from floatsys.errors import HydroFileError, MissingHydroFileError
from floatsys.io._wamit_common import (
    OutHeader,
    Row,
    WamitCoefficients,
    build_hydro,
    check_index,
    column_count_error,
    first_duplicate,
    incomplete_groups,
    is_number,
    read_lines,
    rows_to_array,
)

NUMERIC_SUFFIXES = (".1", ".3", ".3fk", ".3sc", ".hst")
_F1 = ("PER", "I", "J", "Abar", "Bbar")
_F3 = ("PER", "BETA", "I", "Mod", "Pha", "Re(X)", "Im(X)")
_FH = ("I", "J", "C")


def _is_header(toks: list[str], path: Path) -> bool:
    """Whether the first line is a text header; a damaged data row there is an error.

    A header is text (WAMIT's " WAMIT Numeric Output -- Filename ..."): a first line that does
    not start with a number but whose fields are mostly numbers is a data row with a stray
    character, and dropping it as a header would lose that row silently.
    """
    if is_number(toks[0]):
        return False
    numbers = sum(is_number(t) for t in toks)
    if 2 * numbers >= len(toks):
        raise HydroFileError(f"the first row starts with {toks[0]!r} but {numbers} of its "
                             f"{len(toks)} fields are numbers: a damaged data row, not a header "
                             "(a header line is text)", file=path, line=1, field=toks[0][:20])
    return True


def _data_rows(path: Path) -> list[Row]:
    """Tokenised non-blank rows; a first line of text is a header (see :func:`_is_header`)."""
    lines = read_lines(path)
    rows: list[Row] = []
    for idx, line in enumerate(lines):
        toks = line.split()
        if not toks:
            continue
        if idx == 0 and _is_header(toks, path):
            continue
        rows.append((idx + 1, toks))
    if not rows:
        raise HydroFileError("the file holds no data rows (empty or header only)", file=path,
                             line=len(lines) + 1 if lines else 1)
    return rows


def _fixed_columns(rows: list[Row], fields: tuple[str, ...], path: Path) -> np.ndarray:
    for line, toks in rows:
        if len(toks) != len(fields):
            raise column_count_error(line, len(toks), fields, path, str(len(fields)))
    return rows_to_array(rows, fields, path)


def _period_kind(per: np.ndarray, lines: np.ndarray, path: Path) -> None:
    bad = (per < 0) & (per != -1.0)
    if bad.any():
        k = int(np.argmax(bad))
        raise HydroFileError(f"period {per[k]:g} is negative (only -1, the zero-frequency "
                             "limit, may be)", file=path, line=int(lines[k]), field="PER")


def _required(stem: Path, suffix: str, what: str) -> Path:
    found = _find(stem, suffix)
    if found is None:
        raise MissingHydroFileError(
            f"the WAMIT numeric set {stem.name} needs its {what} file {stem.name}{suffix}, "
            "which does not exist", file=stem.with_name(stem.name + suffix))
    return found


def _find(stem: Path, suffix: str) -> Path | None:
    for cand in (stem.with_name(stem.name + suffix), stem.with_name(stem.name + suffix.upper())):
        if cand.is_file():
            return cand
    return None


def numeric_stem(path: str | PathLike[str]) -> Path:
    """The stem of a numeric set from any of its files (``rm3.3fk`` -> ``rm3``) or the stem."""
    p = Path(path)
    for suffix in sorted(NUMERIC_SUFFIXES, key=len, reverse=True):
        if p.name.lower().endswith(suffix) and len(p.name) > len(suffix):
            return p.with_name(p.name[: -len(suffix)])
    return p


@dataclass
class Radiation:
    """A parsed ``.1`` file; arrays indexed by global DOF (0-based), nondimensional."""

    period: np.ndarray  # (n_w,) s, finite, in file order of first appearance
    abar: np.ndarray  # (n_w, n, n)
    bbar: np.ndarray  # (n_w, n, n)
    abar_zero: np.ndarray | None  # PER = -1 rows
    abar_inf: np.ndarray | None  # PER = 0 rows
    n: int  # 6 x number of bodies


def parse_radiation(path: Path, n: int | None = None) -> Radiation:
    """Parse a ``.1`` file; ``n`` (DOF count) bounds the indices when known."""
    rows = _data_rows(path)
    for line, toks in rows:
        if len(toks) not in (4, 5):
            raise column_count_error(line, len(toks), _F1, path, "4 or 5")
    padded = [(line, toks if len(toks) == 5 else [*toks, "0"]) for line, toks in rows]
    v = rows_to_array(padded, _F1, path)
    lines = np.array([r[0] for r in rows], dtype=int)
    has_b = np.array([len(t) == 5 for _, t in rows])
    per = v[:, 0]
    _period_kind(per, lines, path)
    finite = per > 0
    if (finite & ~has_b).any():
        k = int(np.argmax(finite & ~has_b))
        raise column_count_error(int(lines[k]), 4, _F1, path, "5")
    i = check_index(v[:, 1], lines, "I", path, n) - 1
    j = check_index(v[:, 2], lines, "J", path, n) - 1
    n_dof = n if n is not None else 6 * int(np.ceil((max(i.max(), j.max()) + 1) / 6))
    periods, first = np.unique(per[finite], return_index=True)
    periods = periods[np.argsort(first)]  # file order
    pidx = np.full(per.size, -1, dtype=int)
    lookup = {p: k for k, p in enumerate(periods)}
    pidx[finite] = [lookup[p] for p in per[finite]]
    pidx[per == -1.0] = len(periods)
    pidx[per == 0.0] = len(periods) + 1
    d = first_duplicate((pidx * n_dof + i) * n_dof + j)
    if d is not None:
        raise HydroFileError(f"second row for PER={per[d]:g}, I={i[d] + 1}, J={j[d] + 1}",
                             file=path, line=int(lines[d]), field="I")
    nw = len(periods)
    a = np.zeros((nw + 2, n_dof, n_dof))
    b = np.zeros((nw + 2, n_dof, n_dof))
    seen = np.zeros((nw, n_dof, n_dof), dtype=bool)
    a[pidx, i, j] = v[:, 3]
    b[pidx, i, j] = v[:, 4]
    seen[pidx[finite], i[finite], j[finite]] = True
    if nw == 0:
        raise HydroFileError("no finite period (only PER = -1 / 0 rows)", file=path,
                             line=int(lines[-1]), field="PER")
    bad = incomplete_groups(seen)
    if bad.size:
        k = int(bad[0])
        last = int(lines[pidx == k].max())
        raise HydroFileError(
            f"period {periods[k]:g} s lists {int(seen[k].sum())} of the "
            f"{int(seen.any(0).sum())} (I,J) pairs other periods list: the file is truncated "
            "or corrupted", file=path, line=last, field="I")
    return Radiation(
        period=periods,
        abar=a[:nw],
        bbar=b[:nw],
        abar_zero=a[nw] if (per == -1.0).any() else None,
        abar_inf=a[nw + 1] if (per == 0.0).any() else None,
        n=n_dof,
    )


#: Periods of two files of a set match to this relative tolerance (some files print 6, others
#: 7 significant digits: 0.314159E+03 in .3fk, 3.141593E+02 in .3).
PERIOD_RTOL = 1e-5


def _match_periods(per: np.ndarray, periods: np.ndarray) -> np.ndarray:
    """Index into ``periods`` of each value of ``per`` (-1 when none is within PERIOD_RTOL)."""
    order = np.argsort(periods)
    ref = periods[order]
    pos = np.searchsorted(ref, per)
    lo = np.clip(pos - 1, 0, ref.size - 1)
    hi = np.clip(pos, 0, ref.size - 1)
    near = np.where(np.abs(ref[hi] - per) < np.abs(ref[lo] - per), hi, lo)
    ok = np.abs(ref[near] - per) <= PERIOD_RTOL * np.abs(per)
    return np.where(ok, order[near], -1)


def parse_excitation(path: Path, periods: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Parse a ``.3``-type file onto the given periods; return (heading_deg, xbar).

    ``xbar`` has shape (n_w, n_beta, n), complex, from the Re and Im columns.
    """
    rows = _data_rows(path)
    v = _fixed_columns(rows, _F3, path)
    lines = np.array([r[0] for r in rows], dtype=int)
    per = v[:, 0]
    _period_kind(per, lines, path)
    keep = per > 0  # WAMIT's limit rows carry no wave excitation
    v, lines, per = v[keep], lines[keep], per[keep]
    if per.size == 0:
        raise HydroFileError("no finite period rows", file=path, line=1, field="PER")
    i = check_index(v[:, 2], lines, "I", path, n) - 1
    pidx = _match_periods(per, periods)
    if (pidx < 0).any():
        k = int(np.argmax(pidx < 0))
        raise HydroFileError(f"period {per[k]:g} s is not among the radiation file's periods",
                             file=path, line=int(lines[k]), field="PER")
    missing = np.setdiff1d(np.arange(periods.size), pidx)
    if missing.size:
        raise HydroFileError(
            f"period {periods[missing[0]]:g} s of the radiation file has no excitation rows: "
            "the file is truncated or incomplete", file=path, line=int(lines.max()),
            field="PER")
    headings = np.unique(v[:, 1])
    hidx = np.searchsorted(headings, v[:, 1])
    d = first_duplicate((pidx * headings.size + hidx) * n + i)
    if d is not None:
        raise HydroFileError(f"second row for PER={per[d]:g}, BETA={v[d, 1]:g}, I={i[d] + 1}",
                             file=path, line=int(lines[d]), field="I")
    x = v[:, 5] + 1j * v[:, 6]
    # Mod is printed beside Re/Im: a disagreement means a damaged (e.g. cut) number.
    mod = v[:, 3]
    off = np.abs(mod - np.abs(x)) > 2e-3 * np.maximum(mod, np.abs(x)) + 1e-5
    if off.any():
        k = int(np.argmax(off))
        raise HydroFileError(f"Mod = {mod[k]:g} but |Re + i Im| = {abs(x[k]):g}: the row is "
                             "corrupted", file=path, line=int(lines[k]), field="Mod")
    xbar = np.zeros((periods.size, headings.size, n), dtype=complex)
    seen = np.zeros(xbar.shape, dtype=bool)
    xbar[pidx, hidx, i] = x
    seen[pidx, hidx, i] = True
    bad = incomplete_groups(seen)
    if bad.size:
        k = int(bad[0])
        raise HydroFileError(
            f"period {periods[k]:g} s lacks headings or DOFs that other periods list: the file "
            "is truncated or corrupted", file=path, line=int(lines[pidx == k].max()),
            field="I")
    return headings, xbar


def parse_hydrostatics(path: Path, n: int) -> np.ndarray:
    """Parse a ``.hst`` file into the (n, n) nondimensional restoring matrix."""
    rows = _data_rows(path)
    v = _fixed_columns(rows, _FH, path)
    lines = np.array([r[0] for r in rows], dtype=int)
    i = check_index(v[:, 0], lines, "I", path, n) - 1
    j = check_index(v[:, 1], lines, "J", path, n) - 1
    d = first_duplicate(i * n + j)
    if d is not None:
        raise HydroFileError(f"second row for I={i[d] + 1}, J={j[d] + 1}", file=path,
                             line=int(lines[d]), field="I")
    c = np.zeros((n, n))
    c[i, j] = v[:, 2]
    _check_full_listing(i, j, lines, n, path)
    return c


def _check_full_listing(i: np.ndarray, j: np.ndarray, lines: np.ndarray, n: int,
                        path: Path) -> None:
    """A ``.hst`` listing some complete row (WAMIT's full 6N x 6N form) must list every pair.

    A full listing cut at a row boundary has no damaged line, and its missing pairs would read
    as zeros; sparse files (no complete row) are not affected.
    """
    m = 6 * int(np.ceil((max(i.max(), j.max()) + 1) / 6))
    present = np.zeros((m, m), dtype=bool)
    present[i, j] = True
    if not present.all(axis=1).any():
        return  # sparse listing: pairs not listed are zero
    last = int(lines.max())
    if not present.all():
        mi, mj = np.argwhere(~present)[0]
        raise HydroFileError(
            f"the file lists complete rows (every J = 1..{m}) as WAMIT writes a .hst, but "
            f"{int((~present).sum())} of the {m * m} pairs are missing, the first "
            f"I={mi + 1}, J={mj + 1}: the file is truncated", file=path, line=last, field="I")
    if m < n:
        raise HydroFileError(
            f"the file lists the full restoring matrix of {m // 6} body(ies) (DOFs 1..{m}) but "
            f"the radiation file has {n // 6}: the file is truncated or belongs to another run",
            file=path, line=last, field="I")


def _sibling_out(stem: Path) -> Path | None:
    for suffix in (".out", ".out.wamit", ".OUT"):
        cand = stem.with_name(stem.name + suffix)
        if cand.is_file():
            return cand
    return None


def parse_numeric(stem: Path) -> tuple[WamitCoefficients, OutHeader | None]:
    """Parse the numeric set of ``stem`` (and the header of a ``.out`` beside it)."""
    f1 = _required(stem, ".1", "radiation")
    f3 = _required(stem, ".3", "excitation")
    fh = _required(stem, ".hst", "hydrostatics")
    header = None
    out = _sibling_out(stem)
    if out is not None:
        from floatsys.io.wamit_out import read_out_header

        header = read_out_header(out)
    n_out = 6 * header.n_body if header is not None and header.n_body else None
    rad = parse_radiation(f1, n_out)
    n = rad.n
    periods = rad.period
    headings, xbar = parse_excitation(f3, periods, n)
    parts: dict[str, np.ndarray | None] = {".3fk": None, ".3sc": None}
    used = [f1, f3, fh]
    for suffix in parts:
        fp = _find(stem, suffix)
        if fp is not None:
            used.append(fp)
            h_part, parts[suffix] = parse_excitation(fp, periods, n)
            if h_part.shape != headings.shape or not np.allclose(h_part, headings):
                raise HydroFileError(f"headings {h_part.tolist()} differ from the .3 file's "
                                     f"{headings.tolist()}", file=fp, field="BETA")
    co = WamitCoefficients(
        source=f"{stem} (WAMIT numeric .1/.3/.hst)",
        file=f1,
        n_body=n // 6,
        period=periods,
        abar=rad.abar,
        bbar=rad.bbar,
        abar_inf=rad.abar_inf,
        abar_zero=rad.abar_zero,
        heading_deg=headings,
        xbar=xbar,
        cbar=parse_hydrostatics(fh, n),
        fk_bar=parts[".3fk"],
        sc_bar=parts[".3sc"],
        attrs={
            "format": "WAMIT numeric",
            "files": ", ".join(f.name for f in used),
            "excitation_source": "diffraction (WAMIT .3 Re/Im)",
            "hydrostatics_source": "WAMIT .hst",
        },
    )
    if header is not None and header.n_body and header.n_body != co.n_body:
        raise HydroFileError(f"the numeric files have {co.n_body} bodies but {header.file.name} "
                             f"has {header.n_body}", file=f1, field="I")
    return co, header


def read_wamit_numeric(
    path: str | PathLike[str],
    *,
    rho: float | None = None,
    g: float | None = None,
    require_limits: bool = True,
    validate: bool = True,
) -> xr.Dataset:
    """Read a WAMIT numeric set (``.1``, ``.3``, ``.hst``, optional ``.3fk``/``.3sc``).

    Parameters
    ----------
    path
        Any file of the set (``rm3.1``, ``rm3.hst``, ...) or the stem without suffix (``rm3``).
    rho
        Water density (kg/m^3). Required unless a ``.out`` beside the files prints it.
    g
        Gravity (m/s^2). Required unless a ``.out`` with the same stem lies beside the files.
    require_limits
        When True (default) a ``.1`` without PER = 0 rows (infinite frequency) is an error;
        when False the added mass at the highest frequency stands in, with a warning and
        ``attrs["added_mass_inf_source"]`` saying so.
    validate
        Run the HydroData checks (symmetry, NaN, ...); False only to inspect a file that
        fails them.

    Returns
    -------
    xarray.Dataset
        HydroData (SI). ``excitation_force`` from ``.3``; ``froude_krylov_force`` from
        ``.3fk`` and ``diffraction_force`` (scattering part) from ``.3sc`` when present.
        ``water_depth`` is inf unless a ``.out`` beside the files states it.
        ``hydrostatics_include_gravity`` follows the ``.out``'s centre of gravity, and is
        False (WAMIT's usual VCG = 0 set-up, recorded as an assumption in
        ``attrs["hydrostatics_gravity_basis"]``) when there is no ``.out``.

    Raises
    ------
    MissingHydroFileError
        The ``.1``, ``.3`` or ``.hst`` file of the set does not exist.
    MissingDensityError
        rho is neither given nor printed in a ``.out`` beside the files.
    HydroFileError
        g is missing, or a file is empty, truncated or corrupted (bad column count, a value that
        does not parse or is not finite, a DOF index out of range, periods that do not match
        between files); names file, line and field.
    """
    stem = numeric_stem(path)
    co, header = parse_numeric(stem)
    what = (f"the WAMIT numeric files {stem.name}.*" +
            (f" (and {header.file.name})" if header is not None else
             " (no .out with the same name beside them)"))
    return build_hydro(co, header, rho=rho, g=g, require_limits=require_limits, what=what,
                       validate=validate)
