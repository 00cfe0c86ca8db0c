"""Bundled URDF models (generated from kicklab.robot by kicklab.urdf)."""
