"""The notebooks run end to end at their stored parameters (nothing overridden), executed by nbclient.

Run only these: ``python -m pytest tests/test_notebooks.py`` (or ``-m notebook``).
"""

import time
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = Path(__file__).resolve().parents[1] / "notebooks"
NAMES = sorted(p.stem for p in NOTEBOOKS.glob("*.ipynb"))


def test_notebooks_found():
    assert NAMES == [
        "master_curve",
        "parameter_study",
        "pressure_evolution",
        "rough_surface",
        "sliding_comparison",
        "sweep_map",
    ]


@pytest.mark.slow
@pytest.mark.notebook
@pytest.mark.parametrize("name", NAMES)
def test_notebook_runs_as_stored(name, tmp_path):
    nb = nbformat.read(NOTEBOOKS / f"{name}.ipynb", as_version=4)
    assert all(
        not c.get("outputs") and c.get("execution_count") is None for c in nb.cells if c.cell_type == "code"
    ), "store notebooks without outputs"
    t = time.perf_counter()
    NotebookClient(
        nb, timeout=600, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    ).execute()
    print(f"{name}: {time.perf_counter() - t:.1f} s")
    assert list(tmp_path.glob("*.png")), "the notebook saves its figures"
