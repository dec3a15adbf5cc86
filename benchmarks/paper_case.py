"""Paper case at several resolutions: friction range, iterations and time per phase.

Run: python benchmarks/paper_case.py [cells ...]   (outside the test suite)
"""

import sys
import time

import spectralrecip as sr
from spectralrecip.reference import hertz


def main(cells_list):
    base = sr.load_scene()
    print(
        f"{'cells':>5} {'n':>4} {'setup s':>8} {'s/phase':>8} {'iter':>9} {'gmres':>11} "
        f"{'mu min':>9} {'mu max':>9} {'W/(Fn xi0)':>11} {'hertz a,p0,delta (elastic)':>28}"
    )
    for cells in cells_list:
        d = {
            "material": {"E0": 1.0, "Einf": 11.0, "tau": 5.0, "nu": 0.5},
            "indenter": {"R": 1.0},
            "motion": {"xi0": 1.0, "omega": 1.0},
            "load": {"Fn": base.Fn},
            "grid": {"cells": cells},
            "output": {"fields": ["pressure"]},
        }
        t = time.perf_counter()
        ds = sr.solve(sr.load_scene(d))
        run = time.perf_counter() - t
        d["material"]["Einf"] = 1.0
        el = sr.solve(sr.load_scene({**d, "phases": {"wt": [0.0]}}))
        H = hertz(base.Fn, 1.0, 1.0 / 0.75)
        errs = (
            float(el.recip.contact_radius()[0]) / H.a - 1,
            float(el.pressure.max()) / H.p0 - 1,
            float(el.penetration[0]) / H.delta - 1,
        )
        it, lin = ds.iterations.values, ds.linear_iterations.values
        print(
            f"{cells:5d} {ds.attrs['n']:4d} {ds.attrs['kernel_setup_time']:8.2f} "
            f"{(run - ds.attrs['kernel_setup_time']) / ds.sizes['wt']:8.3f} "
            f"{it.min():3d}-{it.max():<3d}({it.mean():.1f}) {lin.min():4d}-{lin.max():<5d} "
            f"{float(ds.mu.min()):9.5f} {float(ds.mu.max()):9.5f} {ds.recip.dissipated_energy() / (base.Fn * 1.0):11.5f} "
            f"{errs[0]:+.1e} {errs[1]:+.1e} {errs[2]:+.1e}  converged={bool(ds.converged.all())}"
        )
        sys.stdout.flush()


if __name__ == "__main__":
    main([int(c) for c in sys.argv[1:]] or [32, 64])
