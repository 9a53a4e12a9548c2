"""Sweep persistence: one record per finished task in a sidecar directory, and the assembled
Dataset written atomically.

Layout for ``out = sweep.nc``::

    sweep.nc            the assembled Dataset (written last, temp file + os.replace)
    sweep.nc.parts/     manifest.json (what the sweep is) and one <task key>.json per task

Every file is written to a temporary name in the same directory and renamed into place, so a
killed sweep leaves only complete records; ``resume`` reads them back and runs the rest. A record
read back is used only when it is one this sweep could have written (:func:`record_problem`:
its file name, key and grid index agree, its fields have the right types and shapes); any
other is ignored, with one :class:`SweepWarning` for all of them, and its task runs again.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import warnings
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from floatsys.errors import FloatsysWarning, SweepError
from floatsys.preflight import honour_umask

#: Schema of the metrics: name -> (extra dimension or None, its labels, unit, description).
Schema = Mapping[str, tuple[str | None, list[str], str, str]]
#: Problems named in the warning about ignored records (the count is always given).
_SHOWN = 5


class SweepWarning(FloatsysWarning):
    """Saved sweep records that were ignored on resume (their tasks run again)."""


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

    def __init__(self, out: Path | None, manifest: Mapping[str, Any], resume: bool,
                 tasks: Mapping[str, Sequence[int]] | None = None,
                 schema: Schema | None = None) -> None:
        """Open the records of ``out``.

        Parameters
        ----------
        out
            The sweep output file (``None``: records in memory only).
        manifest
            What the sweep is; on resume it must equal the saved one.
        resume
            Keep the saved records (else they are deleted).
        tasks
            Task key -> grid index of every task of the sweep: a saved record is kept only
            when its key is one of them and its index is that key's.
        schema
            The default metrics' shapes (see :func:`record_problem`).
        """
        self.dir = None if out is None else parts_dir(out)
        self.records: dict[str, dict[str, Any]] = {}
        self.tasks = None if tasks is None else {k: list(v) for k, v in tasks.items()}
        self.schema = dict(schema or {})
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
            if not isinstance(old, dict):
                raise SweepError(f"{mpath}: not a sweep manifest (a JSON {type(old).__name__}); "
                                 "run without --resume to start again")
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
        problems: list[str] = []
        for path in sorted(self.dir.glob("*.json")):
            if path.name == "manifest.json":
                continue
            try:
                rec = json.loads(path.read_text(encoding="utf-8"))
            except (OSError, ValueError) as exc:  # not written by a sweep (writes are atomic)
                problems.append(f"{path.name}: not readable JSON ({type(exc).__name__})")
                continue
            problem = record_problem(rec, path.name, self.tasks, self.schema)
            if problem is not None:
                problems.append(f"{path.name}: {problem}")
                continue
            self.records[rec["key"]] = rec
        if problems:
            shown = "; ".join(problems[:_SHOWN])
            more = f"; and {len(problems) - _SHOWN} more" if len(problems) > _SHOWN else ""
            warnings.warn(f"{self.dir}: ignored {len(problems)} saved record(s) that this sweep "
                          f"did not write; their tasks run again: {shown}{more}", SweepWarning,
                          stacklevel=4)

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


def _number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


def record_problem(rec: Any, filename: str, tasks: Mapping[str, Sequence[int]] | None,
                   schema: Schema) -> str | None:
    """Why a saved record is not one this sweep wrote, or ``None`` when it is.

    Parameters
    ----------
    rec
        The parsed JSON of one record file.
    filename
        Its file name (a record is saved as ``<key>.json``).
    tasks
        Task key -> grid index of the sweep (``None``: keys and indices are not checked).
    schema
        Metric name -> (extra dimension or None, labels, unit, description): a metric with an
        extra dimension is a list of one number per label, any other metric one number.
    """
    if not isinstance(rec, dict):
        return f"a JSON {type(rec).__name__}, not a record"
    key = rec.get("key")
    if not isinstance(key, str):
        return "no task key"
    if filename != f"{_safe(key)}.json":
        return f"holds the record of task {key!r}, which is saved under another name"
    index = rec.get("index")
    if tasks is not None:
        if key not in tasks:
            return f"task {key!r} is not in this sweep's grid"
        if not (isinstance(index, list) and all(isinstance(i, int) and not isinstance(i, bool)
                                                for i in index) and index == list(tasks[key])):
            return f"index {index!r} is not {list(tasks[key])} of task {key!r}"
    status = rec.get("status")
    if status not in ("ok", "failed"):
        return f"status {status!r} (expected 'ok' or 'failed')"
    if not isinstance(rec.get("error", ""), str) or (status == "failed" and not rec.get("error")):
        return "a failed task without its error text"
    for field in ("wall_time_s", "cpu_time_s"):
        if rec.get(field) is not None and not _number(rec[field]):
            return f"{field} {rec[field]!r} is not a number"
    metrics = rec.get("metrics", {})
    if not isinstance(metrics, dict):
        return "metrics is not a mapping"
    if status == "ok" and "absorbed_power" in schema and "absorbed_power" not in metrics:
        return "an ok task without absorbed_power"
    for name, value in metrics.items():
        extra, labels = schema.get(name, (None, []))[:2]
        if extra:
            if not (isinstance(value, list) and len(value) == len(labels)
                    and all(_number(v) for v in value)):
                return f"metric {name} is not a list of {len(labels)} numbers ({extra})"
        elif not _number(value):
            return f"metric {name} is not a number"
    return None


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
