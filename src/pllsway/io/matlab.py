"""MATLAB files: v5 (scipy.io) and v7.3 (HDF5, h5py), named numeric variables only.

The default variable names are the paper's own layout (Results A): ``Q`` the quiet-standing
CoP vector, ``U`` and ``Y`` the platform and CoP of the trials (samples x trials), ``fs`` the
sampling rate. Only plain numeric arrays are read; structs, cells, objects and function
handles are refused (nothing from a file is ever executed or unpickled).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..errors import PllswayInputError
from .input_files import check_input_file
from .recording import LENGTH_TO_MM, Recording, to_mm

__all__ = ["MatOptions", "read_mat"]

_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"


@dataclass(frozen=True)
class MatOptions:
    """Variable names and units of a MATLAB file.

    Attributes
    ----------
    quiet_var, platform_var, cop_var, fs_var : str
        Variable names (default: the paper's Q, U, Y, fs). A missing quiet variable is
        allowed; the others are required (or `fs` given).
    cop_unit : str
        Unit of Q and Y ("mm" by default: the paper's unit).
    platform_unit : str
        Unit of U: "mm", "cm", "m" or "deg".
    fs : float or None
        Sampling rate, Hz, when the file has no fs variable.
    """

    quiet_var: str = "Q"
    platform_var: str = "U"
    cop_var: str = "Y"
    fs_var: str = "fs"
    cop_unit: str = "mm"
    platform_unit: str = "mm"
    fs: float | None = None


def _load_v5(path: Path, names) -> dict:
    import scipy.io

    try:
        raw = scipy.io.loadmat(path, variable_names=list(names), squeeze_me=False,
                               struct_as_record=True, mat_dtype=False)
    except (ValueError, TypeError, OSError, NotImplementedError) as exc:
        raise PllswayInputError(f"cannot read as a MATLAB v5 file ({exc})", source=path) from None
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _load_v73(path: Path, names) -> dict:
    import h5py

    out = {}
    try:
        with h5py.File(path, "r") as fh:
            for name in names:
                if name not in fh:
                    continue
                obj = fh[name]
                if not isinstance(obj, h5py.Dataset):
                    raise PllswayInputError("is not a plain numeric array (a struct or cell)",
                                            source=path, field=name)
                cls = obj.attrs.get("MATLAB_class", b"double")
                cls = cls.decode() if isinstance(cls, bytes) else str(cls)
                if cls not in ("double", "single", "int8", "int16", "int32", "int64", "uint8",
                               "uint16", "uint32", "uint64"):
                    raise PllswayInputError(f"MATLAB class {cls!r} is not a numeric array",
                                            source=path, field=name)
                out[name] = np.asarray(obj[()]).T  # HDF5 stores MATLAB arrays transposed
    except OSError as exc:
        raise PllswayInputError(f"cannot read as a MATLAB v7.3 (HDF5) file ({exc})",
                                source=path) from None
    return out


def _numeric(arr, path, name) -> np.ndarray:
    a = np.asarray(arr)
    if a.dtype.kind not in "fiu":
        raise PllswayInputError(f"is not a plain numeric array (dtype {a.dtype})", source=path,
                                field=name)
    return a.astype(float)


def _columns(a: np.ndarray, path, name) -> np.ndarray:
    """samples x trials (a vector is one trial)."""
    if a.ndim == 1 or min(a.shape) == 1:
        return a.reshape(-1, 1)
    if a.ndim != 2:
        raise PllswayInputError(f"must be a vector or a samples x trials matrix, got shape "
                                f"{a.shape}", source=path, field=name)
    return a


def read_mat(path, options: MatOptions) -> list[Recording]:
    """Read a MATLAB file: the quiet trial (platform None) first, then one per trial column."""
    path = Path(path)
    check_input_file(path)
    if options.cop_unit not in LENGTH_TO_MM:
        raise PllswayInputError(f"cop unit {options.cop_unit!r} must be mm, cm or m",
                                source=path)
    with open(path, "rb") as fh:
        head = fh.read(512 + 8)
    names = (options.quiet_var, options.platform_var, options.cop_var, options.fs_var)
    is_h5 = head[512:520] == _HDF5_MAGIC or head[:8] == _HDF5_MAGIC
    raw = _load_v73(path, names) if is_h5 else _load_v5(path, names)
    fs = options.fs
    if options.fs_var in raw:
        fs = float(_numeric(raw[options.fs_var], path, options.fs_var).ravel()[0])
    if fs is None or not np.isfinite(fs) or fs <= 0:
        raise PllswayInputError("no valid sampling rate: the file has no positive "
                                f"{options.fs_var!r}; pass --fs", source=path,
                                field=options.fs_var)
    reader = f"matlab {'v7.3 (h5py)' if is_h5 else 'v5 (scipy.io)'}"
    recs = []
    if options.quiet_var in raw:
        q = _numeric(raw[options.quiet_var], path, options.quiet_var).ravel()
        recs.append(Recording(source=str(path), fs=fs, cop_mm=to_mm(q, options.cop_unit),
                              provenance={"reader": reader, "cop": options.quiet_var,
                                          "cop_unit": options.cop_unit}))
    for name in (options.platform_var, options.cop_var):
        if name not in raw:
            raise PllswayInputError("variable not found", source=path, field=name)
    U = _columns(_numeric(raw[options.platform_var], path, options.platform_var), path,
                 options.platform_var)
    Y = _columns(_numeric(raw[options.cop_var], path, options.cop_var), path, options.cop_var)
    if U.shape != Y.shape:
        raise PllswayInputError(f"{options.platform_var} has shape {U.shape} but "
                                f"{options.cop_var} has {Y.shape}", source=path)
    unit = options.platform_unit
    for i in range(U.shape[1]):
        plat = U[:, i] if unit == "deg" else to_mm(U[:, i], unit)
        recs.append(Recording(
            source=str(path), fs=fs, cop_mm=to_mm(Y[:, i], options.cop_unit), platform=plat,
            platform_unit="deg" if unit == "deg" else "mm",
            provenance={"reader": reader, "platform": f"{options.platform_var}[:, {i}]",
                        "cop": f"{options.cop_var}[:, {i}]", "cop_unit": options.cop_unit,
                        "platform_unit_in_file": unit, "column": i}))
    return recs
