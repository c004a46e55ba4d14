"""Command line of pllsway (click): a thin layer over `pllsway.app` and the library."""

from .main import main

__all__ = ["main"]
