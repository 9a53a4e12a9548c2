"""Sweep persistence: one record per finished task in a sidecar directory, and the assembled
Dataset written atomically.

Layout for ``out = sweep.nc``::

    sweep.nc            the assembled Dataset (written last, temp file + os.replace)
    sweep.nc.parts/     manifest.json (what the sweep is) and one <task key>.json per task

Every file is written to a temporary name in the same directory and renamed into place, so a
killed sweep leaves only complete records; ``resume`` reads them back and runs the rest.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from floatsys.errors import SweepError
from floatsys.preflight import honour_umask


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file and ``os.replace``."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    honour_umask(fd)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def parts_dir(out: Path) -> Path:
    """The sidecar directory of a sweep output file."""
    return out.with_name(out.name + ".parts")


class RecordStore:
    """Task records of one sweep on disk (or only in memory when ``out`` is ``None``)."""

    def __init__(self, out: Path | None, manifest: Mapping[str, Any], resume: bool) -> None:
        self.dir = None if out is None else parts_dir(out)
        self.records: dict[str, dict[str, Any]] = {}
        if self.dir is None:
            if resume:
                raise SweepError("resume needs out= (the file whose records are resumed)")
            return
        if not self.dir.parent.is_dir():
            raise SweepError(f"out: {out}: directory {self.dir.parent} does not exist")
        text = json.dumps(manifest, sort_keys=True, indent=1)
        mpath = self.dir / "manifest.json"
        if resume and mpath.exists():
            try:
                old = json.loads(mpath.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:
                raise SweepError(f"{mpath}: cannot read the sweep manifest: {exc}") from exc
            if old != json.loads(text):
                diff = sorted(k for k in set(old) | set(manifest)
                              if old.get(k) != json.loads(text).get(k))
                raise SweepError(f"{mpath}: resume: the saved sweep differs in {diff}; run "
                                 "without --resume to start again")
            self._load()
        else:
            self.dir.mkdir(exist_ok=True)
            for old_record in self.dir.glob("*.json"):
                old_record.unlink()
        atomic_write_text(mpath, text)

    def _load(self) -> None:
        assert self.dir is not None
        for path in sorted(self.dir.glob("*.json")):
            if path.name == "manifest.json":
                continue
            try:
                rec = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue  # cannot happen with atomic writes; a stray file is simply re-run
            self.records[rec["key"]] = rec

    def done(self, key: str) -> bool:
        """True when the task has a record (ok or failed)."""
        return key in self.records

    def add(self, record: Mapping[str, Any]) -> None:
        """Keep a finished task, on disk first."""
        rec = dict(record)
        if self.dir is not None:
            atomic_write_text(self.dir / f"{_safe(rec['key'])}.json",
                              json.dumps(rec, allow_nan=True))
        self.records[rec["key"]] = rec


def _safe(key: str) -> str:
    return "".join(c if c.isalnum() or c in "=._-+" else "_" for c in key)


def assemble(records: Iterable[Mapping[str, Any]], grid: Mapping[str, np.ndarray],
             seeds: Sequence[int], schema: Mapping[str, tuple[str | None, list[str], str, str]],
             grid_attrs: Mapping[str, Mapping[str, Any]], attrs: Mapping[str, Any]
             ) -> xr.Dataset:
    """The sweep Dataset from task records.

    Parameters
    ----------
    records
        Task records (see :func:`floatsys.sweeps.worker.run_task`).
    grid, seeds
        The grid (key -> values) and the seeds: the dimensions, in this order.
    schema
        Metric name -> (extra dimension or ``None``, its labels, unit, description). Metrics
        in the records but not in the schema (user metrics) are scalars without units.
    grid_attrs
        Attributes of each grid coordinate (parameter name, units).
    attrs
        Dataset attributes.
    """
    dims = [*grid, "seed"]
    shape = [len(v) for v in grid.values()] + [len(seeds)]
    records = list(records)
    schema = dict(schema)
    for rec in records:
        for name in rec.get("metrics", {}):
            schema.setdefault(name, (None, [], "", "user metric"))
    data: dict[str, np.ndarray] = {}
    for name, (extra, labels, _, _) in schema.items():
        data[name] = np.full(shape + ([len(labels)] if extra else []), np.nan)
    status = np.full(shape, "missing", dtype=object)
    error = np.full(shape, "", dtype=object)
    wall = np.full(shape, np.nan)
    cpu = np.full(shape, np.nan)
    for rec in records:
        idx = tuple(rec["index"])
        status[idx] = rec["status"]
        error[idx] = rec.get("error", "")
        wall[idx] = rec.get("wall_time_s", math.nan)
        cpu[idx] = rec.get("cpu_time_s", math.nan)
        for name, value in rec.get("metrics", {}).items():
            data[name][idx] = np.asarray(value, dtype=float)
    coords: dict[str, Any] = {k: (k, np.asarray(v, dtype=float), dict(grid_attrs.get(k, {})))
                              for k, v in grid.items()}
    coords["seed"] = ("seed", np.asarray(seeds, dtype=np.int64))
    variables: dict[str, Any] = {}
    for name, (extra, labels, unit, desc) in schema.items():
        vdims = dims + ([extra] if extra else [])
        if extra:
            coords[extra] = (extra, list(labels))
        variables[name] = (vdims, data[name], {"units": unit, "long_name": desc})
    variables["status"] = (dims, status.astype(str), {"long_name": "ok | failed | missing"})
    variables["error"] = (dims, error.astype(str), {"long_name": "error of a failed task"})
    variables["wall_time"] = (dims, wall, {"units": "s", "long_name": "task wall time"})
    variables["cpu_time"] = (dims, cpu, {"units": "s",
                                         "long_name": "task CPU time of its worker process"})
    return xr.Dataset(variables, coords=coords, attrs=dict(attrs))


def save_dataset(ds: xr.Dataset, out: Path) -> Path:
    """Write the sweep Dataset to NetCDF atomically (temporary file, then ``os.replace``)."""
    from floatsys.results import save_results

    return save_results(ds, out)
