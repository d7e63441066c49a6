"""Printable parts from a design manifest: manifold3d solids, trimesh checks and export.

``hardware`` holds every fixed hardware size; ``geometry`` the primitives, features and the
automatic bed split; ``parts`` one builder per part; ``checks`` the printability checks;
``build`` the output folder (STL, 3MF, manifest, setup sheet, renders) and ``batch`` the clinic run.
The CAD floor reads the design manifest and never recomputes kinematics.
"""
