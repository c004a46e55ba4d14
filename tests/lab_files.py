"""Writers of small synthetic lab files (C3D, MATLAB v5 / v7.3, delimited) for the reader tests.

Each writer makes a file from signals whose true values the test knows.
"""

from __future__ import annotations

import numpy as np

FS = 100.0


def standing_signals(n, fs=FS, *, f_platform=0.5, A=1.5, still_s=30.0, moving_s=60.0):
    """Platform (still, sinusoid with a 2 s ramp, still) and a CoP that follows it, mm."""
    t = np.arange(n) / fs
    ramp = np.clip((t - still_s) / 2.0, 0, 1) * (t < still_s + moving_s)
    platform = A * ramp * np.sin(2 * np.pi * f_platform * (t - still_s))
    cop = 3.0 * np.sin(2 * np.pi * 0.2 * t) + 2.0 * ramp * np.cos(2 * np.pi * f_platform * t)
    return t, platform, cop


def write_c3d(path, *, n_frames=300, ratio=10, kind=2, point_rate=100.0, corners=None):
    """A one-plate C3D: Fz ~ 700 N, CoP x = 20 sin(2 pi 0.3 t), y = 5 cos(2 pi 0.2 t) mm.

    Returns the true CoP (x, y) at the analog rate, in mm, plate frame.
    """
    import ezc3d

    c = ezc3d.c3d()
    c["parameters"]["POINT"]["RATE"]["value"] = np.array([point_rate])
    c["parameters"]["POINT"]["LABELS"]["value"] = ["plat"]
    c["parameters"]["POINT"]["UNITS"]["value"] = ["mm"]
    pts = np.zeros((4, 1, n_frames))
    pts[3] = 1
    pts[0, 0] = 2.0 * np.sin(2 * np.pi * 0.5 * np.arange(n_frames) / point_rate)
    c["data"]["points"] = pts
    rate = point_rate * ratio
    t = np.arange(n_frames * ratio) / rate
    fz = 700 + 10 * np.sin(2 * np.pi * 0.5 * t)
    x, y = 20 * np.sin(2 * np.pi * 0.3 * t), 5 * np.cos(2 * np.pi * 0.2 * t)
    c["parameters"]["ANALOG"]["RATE"]["value"] = np.array([rate])
    if kind == 1:
        labels, rows = ["FX", "FY", "FZ", "PX", "PY", "MZ"], [0 * t, 0 * t, fz, x, y, 0 * t]
    else:
        labels, rows = ["FX", "FY", "FZ", "MX", "MY", "MZ"], [0 * t, 0 * t, fz, y * fz, -x * fz,
                                                              0 * t]
    c["parameters"]["ANALOG"]["LABELS"]["value"] = labels
    c["parameters"]["ANALOG"]["UNITS"]["value"] = ["N"] * 6
    c["data"]["analogs"] = np.vstack(rows)[None]
    fp = c["parameters"]["FORCE_PLATFORM"]
    fp["USED"]["value"] = np.array([1])
    fp["TYPE"]["value"] = np.array([kind])
    fp["CHANNEL"]["value"] = np.arange(1, 7).reshape(6, 1)
    fp["ORIGIN"]["value"] = np.zeros((3, 1))
    if corners is None:
        corners = np.array([[250, 300, 0], [-250, 300, 0], [-250, -300, 0], [250, -300, 0]],
                           float)
    fp["CORNERS"]["value"] = corners.T.reshape(3, 4, 1)
    fp["CAL_MATRIX"]["value"] = np.zeros((6, 6, 1))
    c.write(str(path))
    return t, x, y


def write_mat_v5(path, Q, U, Y, fs):
    import scipy.io

    scipy.io.savemat(path, {"Q": Q.reshape(-1, 1), "U": U, "Y": Y, "fs": np.array([[fs]])})


def write_mat_v73(path, Q, U, Y, fs):
    """An HDF5 file laid out as MATLAB -v7.3 writes it (arrays transposed, MATLAB_class)."""
    import h5py

    with h5py.File(path, "w", userblock_size=512) as fh:
        for name, arr in (("Q", Q.reshape(-1, 1)), ("U", U), ("Y", Y), ("fs", np.array([[fs]]))):
            d = fh.create_dataset(name, data=np.asarray(arr, float).T)
            d.attrs["MATLAB_class"] = np.bytes_("double")
    with open(path, "r+b") as fh:
        fh.write(b"MATLAB 7.3 MAT-file".ljust(116) + b"\x00" * 8 + b"\x00\x02IM")
