"""Execute notebooks/convolution_vs_state_space.ipynb (short setting) with nbclient.

The notebook reads ``FLOATSYS_NOTEBOOK_SHORT=1`` in its first cell (shorter runs, fewer fit
orders). Any cell error fails the test; the printed tables are checked for the claims the
notebook's text makes (both paths near the RAO; a low-order fit worse than a higher one).
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from tests.conftest import OES_SPHERE_OUT, SHARED_DATA, shared_file

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

NOTEBOOK = Path(__file__).resolve().parents[1] / "notebooks" / "convolution_vs_state_space.ipynb"


def _stream_text(cell) -> str:
    return "".join(o.get("text", "") for o in cell.get("outputs", [])
                   if o.get("output_type") == "stream")


def test_notebook_runs_in_its_short_setting(monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    shared_file(OES_SPHERE_OUT)  # skips cleanly without the data
    monkeypatch.setenv("FLOATSYS_NOTEBOOK_SHORT", "1")
    monkeypatch.setenv("FLOATSYS_SHARED_DATA", str(SHARED_DATA))
    monkeypatch.setenv("MPLBACKEND", "Agg")
    nb = nbformat.read(NOTEBOOK, as_version=4)
    client = nbclient.NotebookClient(nb, timeout=300, kernel_name="python3",
                                     resources={"metadata": {"path": str(NOTEBOOK.parent)}})
    client.execute()
    text = "\n".join(_stream_text(c) for c in nb.cells if c.cell_type == "code")
    assert "short run" in text
    # section 2: both paths near the RAO at the resonance frequency
    errs = [float(e) for e in re.findall(r"error vs RAO ([0-9.e+-]+)", text)]
    assert len(errs) == 2 and max(errs) < 2e-2
    # section 5: the table of the largest error per radiation form
    table = dict(re.findall(r"^(SS \d+ states|convolution)\s+([0-9.e+-]+)", text, re.M))
    assert "convolution" in table and float(table["convolution"]) < 5e-3
    ss = [float(v) for k, v in table.items() if k.startswith("SS")]
    assert len(ss) >= 2 and ss[0] > ss[-1]  # a higher order is more accurate
