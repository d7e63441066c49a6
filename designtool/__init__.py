"""designtool: design patient-specific cable-driven ankle rehabilitation robots.

Floors, one way: ``anthropometry -> ankle -> sensing -> synthesis -> statics / collision ->
manifest -> cad / simulation``, with ``cli`` and the notebooks on top. Units: mm, N, N*mm, s, W;
degrees at every boundary a person sees, radians inside. See README.md and docs/conventions.md.
"""
__version__ = "0.1.0"
