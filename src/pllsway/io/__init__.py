"""Readers and writers at the edge of pllsway: cohort folders, fit outputs, lab files.

Nothing below this layer imports it; the runs that use it live in `pllsway.app`. The names
below are loaded on first use, so that a light module of this package (`io.atomic`,
`io.outputs`) does not import pandas with it.
"""

_WHERE = {"read_cohort": "cohort_folder", "read_subject": "cohort_folder",
          "read_platform_csv": "cohort_folder", "write_subject": "cohort_folder",
          "write_json": "outputs", "write_csv": "outputs", "prepare_output_dir": "outputs"}

__all__ = ["read_cohort", "read_subject", "read_platform_csv", "write_subject",
           "write_json", "write_csv", "prepare_output_dir"]


def __getattr__(name):
    import importlib

    if name not in _WHERE:
        raise AttributeError(f"module 'pllsway.io' has no attribute {name!r}")
    value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
