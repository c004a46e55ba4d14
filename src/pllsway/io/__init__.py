"""Readers and writers at the edge of pllsway: cohort folders, fit outputs, lab files.

Nothing in the numerical core imports this package.
"""

from .cohort_folder import read_cohort, read_platform_csv, read_subject, write_subject
from .cohort_run import fit_cohort
from .outputs import prepare_output_dir, write_csv, write_json

__all__ = ["read_cohort", "read_subject", "read_platform_csv", "write_subject", "fit_cohort",
           "write_json", "write_csv", "prepare_output_dir"]
