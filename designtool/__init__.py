"""designtool: design patient-specific cable-driven ankle rehabilitation robots.

Layers, imports pointing down only (docs/architecture.md): ``core -> patient -> mechanism ->
design -> io, report -> cad, sim -> batch -> cli``. Units: mm, N, N*mm, s, W; degrees at every
boundary a person sees, radians inside. See README.md and docs/conventions.md.
"""
import os as _os
import sys as _sys

__version__ = "0.1.0"

# BLAS on one thread (issue 32, docs/batch.md "Issue 32"): every matrix here is small (4 x 4 frames, n x 3
# vertices), where OpenBLAS's pool only spins: measured on the default build, 1 s CPU of 7.6 s for nothing
# (scipy's Delaunay.find_simplex alone 0.1-0.4 s). Set before numpy loads its BLAS, so only when designtool
# is imported first; a value the user set is kept (OPENBLAS_NUM_THREADS=4 designtool ...).
if "numpy" not in _sys.modules:
    _os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
