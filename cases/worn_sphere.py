"""Write cases/worn_sphere.npy: the height map of a worn sphere for cases/worn_sphere.toml.

Run: python cases/worn_sphere.py

A sphere R = 1 (paraboloid) whose cap is worn flat to a scar of radius 0.15 (about 0.7 of the
paper's contact radius), sampled every 0.005 over |x|, |y| <= 0.6, in the scenes' length unit R.
"""

from pathlib import Path

import numpy as np

R, scar, spacing, half = 1.0, 0.15, 0.005, 0.6
x = np.arange(-round(half / spacing), round(half / spacing) + 1) * spacing
X, Y = np.meshgrid(x, x, indexing="ij")
h = np.maximum((X**2 + Y**2) / (2 * R), scar**2 / (2 * R))
out = Path(__file__).with_name("worn_sphere.npy")
np.save(out, h)
print(f"wrote {out} ({h.shape[0]} x {h.shape[1]}, spacing {spacing})")
