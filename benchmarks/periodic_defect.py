"""The periodic method's form criteria per case: the lattice defect (T97) and the older mismatch (T92).

Run: python benchmarks/periodic_defect.py [--cases EINF:XI:GAMMA:CELLS:PHASES,...] [--threads 1]
                                          [--name periodic_defect]
Each case is the paper's scene (tests' conftest: E0 = 1, R = 1, omega = 1, the paper's load) with
Einf/E0 = EINF, Xi = XI, Gamma = GAMMA (xi0 = a0 / Gamma), CELLS across 2 a0 and PHASES uniform
phases. Only the kernels are built (no contact solve): the solved phases' time-parametric kernels
K_n, the lattice deposits, and ``lattice_form.OwnKernels``. Reports max_n max |D_n| / max |K_el/Einf|
(T97, the form's criterion, threshold DEFECT_LIMIT), max_n max |D_n| / max |A_n| (T92, the older
one) and the leading-edge relaxation length l = xi0 omega min tau_R over the cell (docs/theory.md
§7.6, §11.7). Writes benchmarks/NAME.md, headed by the command and the commit. Outside the tests.
"""

import argparse
import os
import sys

if __name__ == "__main__":  # BLAS threads must be fixed before numpy is imported
    _t = sys.argv[sys.argv.index("--threads") + 1] if "--threads" in sys.argv else "1"
    os.environ["OPENBLAS_NUM_THREADS"] = os.environ["OMP_NUM_THREADS"] = _t

import warnings  # noqa: E402
from pathlib import Path  # noqa: E402

import _provenance  # noqa: E402
import numpy as np  # noqa: E402
import scipy.fft as sfft  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
from spectralrecip.coupled import Phases  # noqa: E402
from spectralrecip.history import History, history_deposits, lattice_length  # noqa: E402
from spectralrecip.lattice_form import DEFECT_LIMIT, OwnKernels  # noqa: E402
from spectralrecip.phases import mirror_sources, phase_lattice  # noqa: E402
from spectralrecip.surface import surface_of  # noqa: E402
from tests.conftest import make_scene  # noqa: E402

CASES = (
    "11:5:0.22:16:64,11:5:0.22:32:64,11:5:0.22:48:64,11:1:0.22:32:64,11:20:0.22:32:64,"
    "11:5:0.02:32:64,11:5:0.05:32:64,11:5:0.5:32:64,11:0.1:0.22:12:64,11:0.1:0.22:12:256,"
    "11:0.1:0.22:16:32,11:0.1:0.22:16:64,11:0.1:0.22:16:128,11:0.1:0.22:16:256,11:0.1:0.22:32:64,"
    "11:0.1:0.22:32:256,11:0.1:0.22:48:64,11:0.05:0.22:32:64,11:0.03:0.22:32:64,"
    "50:5:0.22:8:64,50:5:0.22:16:64,60:5:0.22:12:32,70:5:0.22:12:32,60:5:0.22:16:64,65:5:0.22:16:64,"
    "90:5:0.22:32:64,100:5:0.22:16:64,100:5:0.22:16:256,100:5:0.22:24:64,100:5:0.22:32:64,"
    "100:5:0.22:48:64,1000:5:0.22:16:64,1000:5:0.22:32:64,1000:5:0.22:32:256,1000:5:0.22:48:64"
)


def criteria(scene) -> tuple[float, float, float]:  # noqa: ANN001
    """(T97), (T92) and l/dx of a scene, from its periodic kernels (``periodic.solve_periodic``'s set-up)."""
    mat, mot = scene.material, scene.motion
    surface = surface_of(scene, "numpy", 1)
    n, dx, rows = surface.frame.n, surface.frame.dx, surface.rows
    wt, _ = phase_lattice(np.asarray(scene.wt, float), scene.solver.periodic_phases)
    source = mirror_sources(wt, scene.mirrored)
    solved = np.flatnonzero(source < 0)
    phases = Phases(surface, wt[solved], "numpy")
    dep = history_deposits(mat, mot, float(wt[0]), wt.size, solved, dx, lattice_length(n, mot.xi0, dx))
    ly = sfft.next_fast_len(2 * rows - 1, real=True)
    own = OwnKernels(phases.K_full, History(dep, solved, n, dx, surface.solid, ly, source, ny=rows), mat.Einf)
    ell = mot.xi0 * mot.omega * min(mat.relaxation_times())
    return float(own.defect.max()), float(own.mismatch.max()), ell / dx


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", default=CASES, help="EINF:XI:GAMMA:CELLS:PHASES,...")
    ap.add_argument("--threads", default="1", help="BLAS threads (OPENBLAS_NUM_THREADS)")
    ap.add_argument("--name", default="periodic_defect", help="output file stem (NAME.md)")
    args = ap.parse_args()
    cmd = _provenance.command("periodic_defect.py", _provenance.options(vars(args)))
    head = (
        f"# The periodic method's form criteria (threshold of (T97): {DEFECT_LIMIT:g})\n\n"
        "| Einf/E0 | Xi | Gamma | cells | phases | defect (T97) | mismatch (T92) | l/dx | form (T97) |\n"
        "|---|---|---|---|---|---|---|---|---|\n"
    )
    rows = []
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        for case in args.cases.split(","):
            Einf, Xi, Gamma, cells, phases = case.split(":")
            scene = make_scene(
                Einf=float(Einf),
                Xi=float(Xi),
                Gamma=float(Gamma),
                cells=int(cells),
                n_phases=int(phases),
                fields=(),
            )
            d, m, ell = criteria(scene)
            form = "lattice" if d > DEFECT_LIMIT else "split"
            rows.append(
                f"| {Einf} | {Xi} | {Gamma} | {cells} | {phases} | {d:.3f} | {m:.3f} | {ell:.3f} | {form} |"
            )
            print(rows[-1], flush=True)
    (ROOT / "benchmarks" / f"{args.name}.md").write_text(
        _provenance.markdown(cmd) + head + "\n".join(rows) + "\n"
    )


if __name__ == "__main__":
    main()
