"""Execute notebooks/fmu_cosimulation.ipynb (short setting) with nbclient.

The notebook reads ``FLOATSYS_NOTEBOOK_SHORT=1`` in its first cell (40 s runs, three steps).
Any cell error fails the test; the printed results are checked for what its text claims: a
valid FMU that matches simulate, and a co-simulation error that halves with the step.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest
from conftest import OES_SPHERE_OUT, SHARED_DATA, shared_file

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "fmu_cosimulation.ipynb"


def _text(nb) -> str:
    return "\n".join(o.get("text", "") for c in nb.cells if c.cell_type == "code"
                     for o in c.get("outputs", []) if o.get("output_type") == "stream")


def test_notebook_runs_in_its_short_setting(monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    from floatsys.models_loader import load_model

    if not load_model("single_body").HYDRO_PATH.exists():
        shared_file(OES_SPHERE_OUT)  # the notebook's fallback; skips cleanly without the data
    monkeypatch.setenv("FLOATSYS_NOTEBOOK_SHORT", "1")
    monkeypatch.setenv("FLOATSYS_SHARED_DATA", str(SHARED_DATA))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOK.parent)}})
    client.execute()
    text = _text(nb)
    assert "short run" in text
    assert text.count("validation problems: none") == 2
    err = float(re.search(r"heave range = ([0-9.e+-]+)", text).group(1))
    assert err < 1e-4
    ratios = re.search(r"halving of the step \(fmpy.ssp\): \[([^\]]+)\]", text).group(1)
    assert all(0.35 < float(r) < 0.65 for r in ratios.split())
