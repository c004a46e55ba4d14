"""C3D files (ezc3d): centre of pressure from force-plate analog channels.

The CoP is computed here from the analog channels and the FORCE_PLATFORM parameters, in
the plate's own frame (x from corner 2 to corner 1, y from corner 4 to corner 1, origin at
the centre of the working surface), for plate types 1-4:

* type 1: the plate outputs the CoP (PX, PY) directly;
* type 2: forces and moments about the transducer origin; the moment about the surface
  centre is M + F x ORIGIN (ORIGIN: surface centre relative to the transducer origin, its z
  made <= 0 as ezc3d and most writers do), and CoP = (-M_y / F_z, M_x / F_z);
* type 3: Kistler 8-channel (fx12, fx34, fy14, fy23, fz1..fz4) with the sensor offsets
  (a, b, c) = ORIGIN; the manufacturer's CoP polynomial (FPCOPPOLY) is applied when given;
* type 4: as type 2 after the 6x6 CAL_MATRIX.

Below `min_force_n` of vertical force (default 20 N) the CoP is undefined (NaN). When the
analog rate is higher than `fs_out`, the CoP is resampled with scipy's polyphase filter
(`resample_poly`, an anti-alias FIR), and every output sample whose filter reaches an
undefined input sample is undefined too: undefined samples are never averaged in.
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction
from pathlib import Path

import numpy as np

from ..errors import PllswayInputError
from .input_files import check_input_file
from .isolation import run_isolated
from .recording import LENGTH_TO_MM, Recording

__all__ = ["C3DOptions", "read_c3d", "plate_cop", "c3d_parameters"]

_AXES = {"x": (0, 1.0), "-x": (0, -1.0), "y": (1, 1.0), "-y": (1, -1.0)}


@dataclass(frozen=True)
class C3DOptions:
    """What to take from a C3D file.

    Attributes
    ----------
    plate : int or None
        Force plate number, 1-based (required when the file has several).
    ap_axis : str or None
        Which plate axis points anterior: "x", "-x", "y" or "-y" (required).
    min_force_n : float
        Vertical force below which the CoP is undefined, N.
    fs_out : float
        Analysis rate, Hz (the paper: 100 Hz).
    platform_channel : str or None
        Analog channel label of the platform motion.
    platform_marker : str or None
        ``LABEL:AXIS`` of a marker on the platform (AXIS x, y or z).
    platform_unit : str or None
        Unit of the platform channel when ANALOG:UNITS does not say (mm, cm, m, deg).
    """

    plate: int | None = None
    ap_axis: str | None = None
    min_force_n: float = 20.0
    fs_out: float = 100.0
    platform_channel: str | None = None
    platform_marker: str | None = None
    platform_unit: str | None = None


def _param(params, group, name, path):
    try:
        return np.asarray(params[group][name]["value"])
    except KeyError:
        raise PllswayInputError(f"parameter {group}:{name} is missing", source=path) from None


def _plate_frame(corners: np.ndarray):
    """Rotation (columns = plate axes in the lab frame) and centre, from 4 corners (3 x 4).

    Corners that span no plane (all zero, as some files store them, or collinear) give a
    rotation of NaN: the CoP in the plate frame does not need it.
    """
    x = corners[:, 0] - corners[:, 1]
    y = corners[:, 0] - corners[:, 3]
    z = np.cross(x, y)
    y = np.cross(z, x)
    norms = [float(np.linalg.norm(v)) for v in (x, y, z)]
    if min(norms) == 0.0 or not np.all(np.isfinite(norms)):
        return np.full((3, 3), np.nan), corners.mean(axis=1)
    R = np.column_stack([v / n for v, n in zip((x, y, z), norms)])
    return R, corners.mean(axis=1)


def _forces_moments(kind, ch, origin, cal, poly):
    """F, M (3 x n) about the surface centre in the plate frame, and a CoP override."""
    if kind == 3:
        a, b, c = origin
        F = np.vstack([ch[0] + ch[1], ch[2] + ch[3], ch[4] + ch[5] + ch[6] + ch[7]])
        M = np.vstack([b * (ch[4] + ch[5] - ch[6] - ch[7]),
                       a * (ch[5] + ch[6] - ch[4] - ch[7]),
                       b * (ch[1] - ch[0]) + a * (ch[2] - ch[3])])
        M = M + np.cross(F.T, np.array([0.0, 0.0, c])).T
        return F, M
    raw = ch[:6]
    if kind == 4:
        raw = cal @ raw
    F, M = raw[:3], raw[3:6]
    M = M + np.cross(F.T, origin).T
    return F, M


def _kistler_poly(x, y, p):
    """Kistler's CoP correction: x -= (p0 y^4 + p1 y^2 + p2) x^3 + (p3 y^4 + p4 y^2 + p5) x."""
    dx = (p[0] * y ** 4 + p[1] * y ** 2 + p[2]) * x ** 3 \
        + (p[3] * y ** 4 + p[4] * y ** 2 + p[5]) * x
    dy = (p[6] * x ** 4 + p[7] * x ** 2 + p[8]) * y ** 3 \
        + (p[9] * x ** 4 + p[10] * x ** 2 + p[11]) * y
    return x - dx, y - dy


def plate_cop(c3d, idx: int, path, min_force_n: float = 20.0):
    """CoP (2 x n, plate frame, position unit of POINT:UNITS) and F_z of plate `idx` (0-based).

    Returns
    -------
    cop : ndarray, shape (2, n)
        CoP in the plate frame, NaN where |F_z| < `min_force_n`.
    fz : ndarray
        Vertical force, force unit of the file.
    frame : (ndarray, ndarray)
        Rotation and centre of the plate in the lab frame (for comparison with ezc3d).
    """
    params = c3d["parameters"]
    kinds = _param(params, "FORCE_PLATFORM", "TYPE", path).astype(int).ravel()
    kind = int(kinds[idx])
    if kind not in (1, 2, 3, 4):
        raise PllswayInputError(f"force plate {idx + 1} has type {kind}; types 1-4 are read",
                                source=path, field="FORCE_PLATFORM:TYPE")
    channels = _param(params, "FORCE_PLATFORM", "CHANNEL", path).astype(int)
    n_ch = 8 if kind == 3 else 6
    chan = channels.reshape(channels.shape[0], -1)[:n_ch, idx] - 1
    analogs = np.asarray(c3d["data"]["analogs"])[0]
    if np.any(chan >= analogs.shape[0]) or np.any(chan < 0):
        raise PllswayInputError("FORCE_PLATFORM:CHANNEL names analog channels the file lacks",
                                source=path, field="FORCE_PLATFORM:CHANNEL")
    ch = analogs[chan].astype(float)
    corners = _param(params, "FORCE_PLATFORM", "CORNERS", path).reshape(3, 4, -1)[:, :, idx]
    origin = _param(params, "FORCE_PLATFORM", "ORIGIN", path).reshape(3, -1)[:, idx].astype(float)
    if kind == 1:
        origin[:2] = 0.0
    if origin[2] > 0:
        origin = -origin
    R, centre = _plate_frame(corners.astype(float))
    if kind == 1:
        fz = ch[2]
        cop = ch[3:5].copy()
    else:
        cal = np.eye(6)
        if kind == 4:
            cm = np.asarray(params["FORCE_PLATFORM"].get("CAL_MATRIX", {}).get("value", []))
            if cm.size >= 36 * (idx + 1):
                cal = cm.reshape(6, 6, -1)[:, :, idx].astype(float)
        F, M = _forces_moments(kind, ch, origin, cal, None)
        fz = F[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            cop = np.vstack([-M[1] / fz, M[0] / fz])
        if kind == 3 and "FPCOPPOLY" in params["FORCE_PLATFORM"]:
            # C3D stores parameters column-major: 12 coefficients per plate, in order
            poly = np.asarray(params["FORCE_PLATFORM"]["FPCOPPOLY"]["value"], float)
            poly = poly.ravel(order="F")
            if poly.size >= 12 * (idx + 1):
                cop = np.vstack(_kistler_poly(cop[0], cop[1], poly[12 * idx: 12 * idx + 12]))
    cop[:, ~(np.abs(fz) >= min_force_n)] = np.nan
    return cop, fz, (R, centre)


def _resample(x: np.ndarray, fs_in: float, fs_out: float) -> np.ndarray:
    """Anti-aliased resampling that keeps undefined samples undefined."""
    from scipy.signal import resample_poly

    if abs(fs_in - fs_out) < 1e-9 * fs_out:
        return x
    frac = Fraction(fs_out / fs_in).limit_denominator(1000)
    up, down = frac.numerator, frac.denominator
    bad = ~np.isfinite(x)
    y = resample_poly(np.where(bad, 0.0, x), up, down)
    if bad.any():
        reach = resample_poly(bad.astype(float), up, down, window=("kaiser", 5.0))
        # any output whose filter touched an undefined input is undefined
        y[np.abs(reach) > 1e-3] = np.nan
    return y


def _platform_signal(c3d, opt: C3DOptions, path, fs_out):
    params = c3d["parameters"]
    if opt.platform_channel:
        labels = [str(s).strip() for s in params["ANALOG"]["LABELS"]["value"]]
        if opt.platform_channel not in labels:
            raise PllswayInputError(f"no analog channel {opt.platform_channel!r}",
                                    source=path, field="ANALOG:LABELS")
        k = labels.index(opt.platform_channel)
        units = params["ANALOG"].get("UNITS", {}).get("value", [])
        unit = opt.platform_unit or (str(units[k]).strip() if k < len(units) else None)
        x = np.asarray(c3d["data"]["analogs"])[0, k].astype(float)
        rate = float(np.ravel(params["ANALOG"]["RATE"]["value"])[0])
    else:
        label, _, axis = str(opt.platform_marker).partition(":")
        labels = [str(s).strip() for s in params["POINT"]["LABELS"]["value"]]
        if label not in labels or axis not in ("x", "y", "z"):
            raise PllswayInputError(f"marker {opt.platform_marker!r} not found (LABEL:AXIS)",
                                    source=path, field="POINT:LABELS")
        x = np.asarray(c3d["data"]["points"])["xyz".index(axis), labels.index(label)]
        unit = opt.platform_unit or str(params["POINT"]["UNITS"]["value"][0]).strip()
        rate = float(np.ravel(params["POINT"]["RATE"]["value"])[0])
    if unit not in (*LENGTH_TO_MM, "deg"):
        raise PllswayInputError(f"platform unit {unit!r} unknown; pass `platform_unit`",
                                source=path, field="platform")
    x = _resample(x, rate, fs_out)
    if unit == "deg":
        return x, "deg"
    return x * LENGTH_TO_MM[unit], "mm"


#: Seconds a C3D file may take to be parsed in its child process: a base (the child's
#: start, a few seconds on a busy machine) and a time per MB of file (ezc3d parses the
#: samples here at about 10 MB/s; 2 s a MB is five times slower), at most 10 minutes. A
#: corrupt 9 kB file that made ezc3d spin waited the whole 60 s of a fixed limit.
C3D_TIME_BASE_S = 15.0
C3D_TIME_PER_MB_S = 2.0
C3D_TIME_LIMIT_S = 600.0


def c3d_time_limit(path: Path) -> float:
    """The seconds `path` may take to be parsed (the constants above)."""
    mb = path.stat().st_size / 1e6
    return min(C3D_TIME_BASE_S + C3D_TIME_PER_MB_S * mb, C3D_TIME_LIMIT_S)


def read_c3d(path, options: C3DOptions) -> Recording:
    """Read the AP CoP (mm, plate frame) and optionally the platform motion of a C3D file.

    ezc3d is a C++ parser, and a corrupt file can crash it (a segmentation fault takes the
    interpreter with it, with no message). So the file is parsed in a child process with a
    time limit (`c3d_time_limit`, in proportion to its size): a crash, a hang or any error
    of the parser is one PllswayInputError naming the file.
    """
    path = Path(path)
    check_input_file(path)
    return run_isolated(_read_c3d_here, path, options, what="C3D",
                        time_limit_s=c3d_time_limit(path))


def _open(path: Path):
    """The parsed C3D file (ezc3d), in the child process, or one PllswayInputError."""
    import ezc3d

    try:
        return ezc3d.c3d(str(path))
    except Exception as exc:  # noqa: BLE001 - ezc3d raises plain RuntimeError/IOError
        raise PllswayInputError(f"cannot read as C3D ({exc})", source=path) from None


def _read_c3d_here(path: Path, options: C3DOptions) -> Recording:
    """`read_c3d` in this process (the child's work)."""
    import ezc3d  # for its version, in the provenance

    c3d = _open(path)
    params = c3d["parameters"]
    if "FORCE_PLATFORM" not in params:
        raise PllswayInputError("no FORCE_PLATFORM group: the file has no force plate",
                                source=path)
    used = int(np.ravel(params["FORCE_PLATFORM"]["USED"]["value"])[0])
    if used < 1:
        raise PllswayInputError("FORCE_PLATFORM:USED is 0", source=path)
    plate = options.plate
    if plate is None:
        if used > 1:
            raise PllswayInputError(f"the file has {used} force plates: pass `plate` "
                                    f"(1-{used})", source=path)
        plate = 1
    if not 1 <= plate <= used:
        raise PllswayInputError(f"`plate` {plate} but the file has {used} plate(s)",
                                source=path)
    if options.ap_axis not in _AXES:
        raise PllswayInputError("pass `ap_axis` (x, -x, y or -y): which plate axis points "
                                "anterior", source=path)
    cop, _, _ = plate_cop(c3d, plate - 1, path, options.min_force_n)
    axis, sign = _AXES[options.ap_axis]
    units = np.ravel(params["POINT"]["UNITS"]["value"]) if "UNITS" in params["POINT"] \
        else np.array(["m"])
    if not units.size:
        raise PllswayInputError("POINT:UNITS is empty: the force plate's corner positions, "
                                "and so the CoP, have no length unit", source=path,
                                field="POINT:UNITS")
    punit = str(units[0]).strip()
    if punit not in LENGTH_TO_MM:
        raise PllswayInputError(f"POINT:UNITS {punit!r} is not a length unit", source=path)
    rate = float(np.ravel(params["ANALOG"]["RATE"]["value"])[0])
    ap = _resample(sign * cop[axis] * LENGTH_TO_MM[punit], rate, options.fs_out)
    platform = unit = None
    if options.platform_channel and options.platform_marker:
        raise PllswayInputError("`platform_channel` and `platform_marker` conflict: give "
                                "one", source=path)
    if options.platform_channel or options.platform_marker:
        platform, unit = _platform_signal(c3d, options, path, options.fs_out)
        n = min(platform.size, ap.size)
        platform, ap = platform[:n], ap[:n]
    prov = {"reader": f"c3d (ezc3d {getattr(ezc3d, '__version__', '?')})", "plate": plate,
            "plate_type": int(np.ravel(params["FORCE_PLATFORM"]["TYPE"]["value"])[plate - 1]),
            "ap_axis": options.ap_axis, "analog_rate_hz": rate, "position_unit": punit,
            "min_force_n": options.min_force_n, "undefined_samples": int(np.isnan(ap).sum())}
    return Recording(source=str(path), fs=float(options.fs_out), cop_mm=ap, platform=platform,
                     platform_unit=unit, provenance=prov)


def c3d_parameters(path) -> dict:
    """What `pllsway info` shows of a C3D file, parsed in a child process like `read_c3d`.

    Returns
    -------
    dict
        ``analog_labels``, ``analog_units`` (lists of str), ``analog_rate`` (Hz or None),
        ``analog_frames`` (int), ``point_labels``, ``point_units`` (lists of str),
        ``point_rate`` (Hz or None), ``plate_types`` (list of int).
    """
    path = Path(path)
    check_input_file(path)
    return run_isolated(_c3d_parameters_here, path, None, what="C3D",
                        time_limit_s=c3d_time_limit(path))


def _c3d_parameters_here(path: Path, _options) -> dict:
    c = _open(path)
    p = c["parameters"]

    def values(group, name):
        return list(np.ravel(p[group][name]["value"])) if name in p.get(group, {}) else []

    def rate(group):
        r = values(group, "RATE")
        return float(r[0]) if r else None

    return {"analog_labels": [str(v).strip() for v in values("ANALOG", "LABELS")],
            "analog_units": [str(v).strip() for v in values("ANALOG", "UNITS")],
            "analog_rate": rate("ANALOG"),
            "analog_frames": int(np.asarray(c["data"]["analogs"]).shape[-1]),
            "point_labels": [str(v).strip() for v in values("POINT", "LABELS")],
            "point_units": [str(v).strip() for v in values("POINT", "UNITS")],
            "point_rate": rate("POINT"),
            "plate_types": [int(t) for t in values("FORCE_PLATFORM", "TYPE")]}
