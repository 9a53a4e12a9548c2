"""Readers and writers of hydrodynamic data files (WAMIT, Capytaine, BEMIO, OpenFAST .ss)."""

from floatsys.io.dispatch import read_hydro

__all__ = ["read_hydro"]
