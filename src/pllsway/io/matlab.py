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

from .._checks import check_fs
from ..errors import PllswayInputError, environment_problem, first_line
from .input_files import check_declared_size, check_input_file, max_input_bytes
from .isolation import run_isolated
from .recording import LENGTH_TO_MM, Recording, to_mm

__all__ = ["MatOptions", "read_mat", "mat_variables"]

_HDF5_MAGIC = b"\x89HDF\r\n\x1a\n"
#: MATLAB classes read as numbers (logical, char, cell, struct, sparse, object are not).
_NUMERIC_CLASSES = ("double", "single", "int8", "int16", "int32", "int64", "uint8", "uint16",
                    "uint32", "uint64")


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


def _is_hdf5(path: Path) -> bool:
    """Whether a MATLAB file is v7.3 (HDF5, after MATLAB's 512-byte header) rather than v5."""
    with open(path, "rb") as fh:
        head = fh.read(512 + 8)
    return head[512:520] == _HDF5_MAGIC or head[:8] == _HDF5_MAGIC


def _parse_failure(exc: Exception, path: Path, what: str) -> PllswayInputError:
    """What a parser's exception on a corrupt file means, as one PllswayInputError (a
    corrupt file trips scipy.io and h5py anywhere: ValueError, zlib.error, IndexError,
    ZeroDivisionError, KeyError, RuntimeError ...). The environment's failures (no memory,
    a full disk) are raised as they are."""
    if environment_problem(exc):
        raise exc
    return PllswayInputError(f"cannot read as a MATLAB {what} file ({first_line(exc)})",
                             source=path)


#: Seconds a MATLAB file may take to be read in its child process.
MAT_TIME_LIMIT_S = 60.0


def _load(path: Path, names, is_h5: bool) -> dict:
    """The named variables of a MATLAB file, read in a child process (`run_isolated`):
    scipy.io's compiled reader and the HDF5 library are C, and a corrupt file can crash
    them (a byte-flipped v5 file did, with a segmentation fault)."""
    return run_isolated(_load_here, path, (tuple(names), max_input_bytes(), is_h5),
                        what="MATLAB", time_limit_s=MAT_TIME_LIMIT_S)


def _load_here(path: Path, task) -> dict:
    """`_load`'s work, in the child."""
    names, limit, is_h5 = task
    return _load_v73(path, names, limit) if is_h5 else _load_v5(path, names, limit)


def _load_v5(path: Path, names, limit: int) -> dict:
    """The named variables of a v5 file, each checked by its declared shape (the header
    scipy lists without decompressing the data) before it is read."""
    import scipy.io

    try:
        declared = scipy.io.whosmat(path)
    except Exception as exc:  # noqa: BLE001 - see _parse_failure
        raise _parse_failure(exc, path, "v5") from None
    wanted = [(name, shape, cls) for name, shape, cls in declared if name in names]
    for name, shape, cls in wanted:
        if cls not in _NUMERIC_CLASSES:
            raise PllswayInputError(f"is not a plain numeric array (MATLAB class {cls!r})",
                                    source=path, field=name)
        check_declared_size(shape, source=path, field=name, limit=limit)
    try:
        raw = scipy.io.loadmat(path, variable_names=[w[0] for w in wanted], squeeze_me=False,
                               struct_as_record=True, mat_dtype=False)
    except Exception as exc:  # noqa: BLE001 - see _parse_failure
        raise _parse_failure(exc, path, "v5") from None
    return {k: v for k, v in raw.items() if not k.startswith("__")}


def _load_v73(path: Path, names, limit: int) -> dict:
    """The named variables of a v7.3 (HDF5) file, each checked by its declared shape."""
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
                cls = cls.decode(errors="replace") if isinstance(cls, bytes) else str(cls)
                if cls not in _NUMERIC_CLASSES:
                    raise PllswayInputError(f"MATLAB class {cls!r} is not a numeric array",
                                            source=path, field=name)
                check_declared_size(obj.shape, source=path, field=name, limit=limit)
                out[name] = np.asarray(obj[()]).T  # HDF5 stores MATLAB arrays transposed
    except PllswayInputError:
        raise
    except Exception as exc:  # noqa: BLE001 - see _parse_failure
        raise _parse_failure(exc, path, "v7.3 (HDF5)") from None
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
    names = (options.quiet_var, options.platform_var, options.cop_var, options.fs_var)
    is_h5 = _is_hdf5(path)
    raw = _load(path, names, is_h5)
    fs = options.fs
    if options.fs_var in raw:
        value = _numeric(raw[options.fs_var], path, options.fs_var)
        if value.size != 1:
            raise PllswayInputError(f"must be one number (the sampling rate, Hz), got shape "
                                    f"{value.shape}", source=path, field=options.fs_var)
        fs = float(value.ravel()[0])
    if fs is None:
        raise PllswayInputError(f"no sampling rate: the file has no {options.fs_var!r}; pass "
                                f"`fs`", source=path, field=options.fs_var)
    check_fs(fs, source=path, field=options.fs_var)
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


def mat_variables(path) -> list[tuple]:
    """The variables of a MATLAB file as (name, shape, class), read in a child process like
    `read_mat` (MATLAB's shape order, as ``whos`` shows it)."""
    path = check_input_file(path)
    return run_isolated(_variables_here, path, _is_hdf5(path), what="MATLAB",
                        time_limit_s=MAT_TIME_LIMIT_S)


def _variables_here(path: Path, is_h5: bool) -> list[tuple]:
    try:
        if not is_h5:
            import scipy.io

            return [(n, tuple(s), c) for n, s, c in scipy.io.whosmat(path)]
        import h5py

        with h5py.File(path, "r") as fh:
            return [(name, tuple(reversed(obj.shape)), str(obj.dtype))
                    for name, obj in fh.items() if isinstance(obj, h5py.Dataset)]
    except Exception as exc:  # noqa: BLE001 - see _parse_failure
        raise _parse_failure(exc, path, "v7.3 (HDF5)" if is_h5 else "v5") from None
