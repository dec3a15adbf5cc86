"""Write cases/master_curve.csv: a measured-looking DMA master curve for cases/master_curve.toml.

Run: python cases/master_curve.py

A broad relaxation spectrum (a Gaussian in log tau over five decades around tau = 1.6, 12 terms,
relaxed modulus 1, glassy about 21.8, in the scenes' units E0 = 1, 1/omega = 1) sampled at 8 points
per decade from omega = 1e-3 to 1e3, with 0.5% seeded multiplicative noise on E' and E'', as a
DMA shift would leave it. The scene fits it by a positive Prony series (docs/theory.md §2.3).
"""

from pathlib import Path

import numpy as np

from spectralrecip.relaxation import prony_modulus

tau = np.logspace(-2.3, 2.7, 12)
E = 4.0 * np.exp(-(((np.log10(tau) - 0.2) / 1.5) ** 2))
omega = np.logspace(-3, 3, 49)
noise = 1.0 + 0.005 * np.random.default_rng(2016).standard_normal((2, omega.size))
Estar = prony_modulus(1.0, E, tau, omega)
rows = ["omega,E_storage,E_loss"] + [
    f"{w:.6g},{a:.6g},{b:.6g}" for w, a, b in zip(omega, Estar.real * noise[0], Estar.imag * noise[1], strict=True)
]
out = Path(__file__).with_name("master_curve.csv")
out.write_text("# made by python cases/master_curve.py\n" + "\n".join(rows) + "\n")
print(f"wrote {out}")
