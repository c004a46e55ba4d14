"""Angle helpers shared by the core."""

import numpy as np

__all__ = ["wrap"]


def wrap(angle):
    """Wrap an angle in rad to (-pi, pi] (scalar in, float out; array in, array out)."""
    out = np.pi - np.mod(np.pi - np.asarray(angle, dtype=float), 2 * np.pi)
    return float(out) if np.ndim(out) == 0 else out
