"""The notebooks run end to end on small grids (their parameter cell is overridden)."""

from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
SMALL = {
    "parameter_study": "cells = 12\nn_phases = 16\nXi_values = [0.1, 1.0, 10.0]",
    "pressure_evolution": "cells = 12\nn_frames = 3",
    "sliding_comparison": "cells = 12\nphases_over_pi = [-0.5, -0.45, 0.0]",
}


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(SMALL))
def test_notebook_runs(name, tmp_path):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), (
        "store notebooks without outputs"
    )
    index = next(i for i, c in enumerate(nb.cells) if "parameters" in c.metadata.get("tags", []))
    nb.cells.insert(index + 1, nbformat.v4.new_code_cell(SMALL[name]))
    NotebookClient(
        nb, timeout=120, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    assert list(tmp_path.glob("*.png")), "the notebook saves its figures"
