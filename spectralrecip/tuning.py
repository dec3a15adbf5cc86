"""Defaults of the numerical tuning options of ``[solver]`` (``scene.Solver``), each with its measurement.

One place for each default: ``scene.Solver`` takes its field defaults from here, and the numerics
that use an option (``active_set.solve_phase``, ``greens.KernelAssembler``, ``march.march``) take
the option's value from the scene (or, called directly, these defaults as keyword defaults). Tests
and benchmarks pass the option; nothing monkeypatches these names. This module imports nothing of
the package, so that any module may import it.
"""

#: ``[solver] step_cells``: the largest indenter move per march step, in cells (dx) of the march's
#: lab grid (docs/theory.md §8); the steps per cycle are 2 pi max|v| / (omega step_cells dx), at
#: least 16 (``[solver] steps_per_cycle`` overrides it). The march's only approximation in time is
#: the stress linear over a step (§8); at one cell per step, halving the step changes mu by
#: < 5e-3 of max|mu| (measured, paper case: 1.9e-3 at 16 cells, 4.3e-3 at 12;
#: ``tests/test_march.py``). The cost per cycle grows like 1/step_cells. Dimensionless (cells).
STEP_CELLS = 1.0

#: ``[solver] subcells``: the sub-lattice refinement of the time-parametric kernel's trail
#: quadrature, h = dx / subcells (docs/theory.md §6.4). The error of the assembled kernel is second
#: order in h: at h = dx/2 its largest error against the real-space hereditary kernel is 6e-3 of
#: max|K|, rms 6e-4 (paper material, xi0 = 3, 10, 40 dx; ``tests/test_greens.py``), and the trail's
#: sub-lattice has subcells points per cell. A thin layer refines it further (``Layer.trail_subcells``).
#: Dimensionless (sub-cells per cell), an integer in [1, 64].
SUBCELLS = 2

#: the largest contact set (cells) solved by LU: the dense fallback of a stalled Krylov solve
#: (a 6000 x 6000 block is 288 MB), and the cap of ``[solver] dense_first``
DENSE_LIMIT = 6000

#: ``[solver] dense_first``: contact sets of up to this many cells are solved by a dense LU
#: factorisation of the bordered system instead of GMRES / projected CG (docs/theory.md §7.3). LU
#: beats ~100 GMRES steps there; measured with the bounding-box products, paper loop, 64 phases: at
#: 32 cells 0.44 s (400) vs 0.45 s (800) vs 0.69 s (GMRES only); at 64 cells LU for 400..800-cell
#: sets was slower: 2.4 s (800) vs 1.5 s (GMRES only, as 400 there). 0: Krylov solves on every set
#: (LU only when they stall). Cells, an integer in [0, ``DENSE_LIMIT``].
DENSE_FIRST = 400

#: ``[solver] inexact_tolerance``: the relative tolerance of the linear solves while the contact set
#: is still moving (inexact Newton); the last solve on the stable set is to ``tolerance``. Measured,
#: paper loop at 64 cells, 64 phases: GMRES steps 3127 -> 2039, solve time 2.1 s -> 1.6 s, mu and
#: penetration equal to 10 digits. 0 (or anything below ``tolerance``): every solve to
#: ``tolerance``. Dimensionless, in [0, 1).
INEXACT_TOLERANCE = 1e-4
