"""Finite-element core: mesh, element matrices, banded assembly, static shape, time integration."""
