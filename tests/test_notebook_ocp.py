"""Execute notebooks/optimal_tether_damping.ipynb with the short settings (nbclient).

The notebook asserts its own consistency (OCP optimum vs the simulation sweep and vs a
simulation at the optimum, time-varying >= constant); this test runs it and reads its summary.
"""

from __future__ import annotations

import ast
import os
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "optimal_tether_damping.ipynb"


def test_notebook_runs_with_short_settings(monkeypatch) -> None:
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    monkeypatch.setenv("FLOATSYS_NOTEBOOK_SHORT", "1")
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(
        [str(NOTEBOOK.parents[1]), os.environ.get("PYTHONPATH", "")]))
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=600, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOK.parents[1])}})
    client.execute()
    texts = [o.get("text", "") for c in nb.cells if c.cell_type == "code"
             for o in c.get("outputs", []) if o.get("output_type") == "stream"]
    line = next(t for t in texts if t.startswith("{'b_opt'"))
    summary = ast.literal_eval(line.strip())
    assert 0 < summary["b_opt"] <= 1e5
    assert summary["P_time_varying"] >= summary["P_opt"] * (1 - 1e-3)
