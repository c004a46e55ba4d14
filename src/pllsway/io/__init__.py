"""Readers and writers at the edge of pllsway: cohort folders, fit outputs, lab files.

Nothing below this layer imports it; the runs that use it live in `pllsway.app`.
"""

from .cohort_folder import read_cohort, read_platform_csv, read_subject, write_subject
from .outputs import prepare_output_dir, write_csv, write_json

__all__ = ["read_cohort", "read_subject", "read_platform_csv", "write_subject",
           "write_json", "write_csv", "prepare_output_dir"]
