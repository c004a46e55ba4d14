"""Readers and writers at the edge of pllsway: cohort folders, fit outputs, lab files.

Nothing below this layer imports it; the runs that use it live in `pllsway.app`. Its
modules are imported by name (`pllsway.io.cohort_folder`, `pllsway.io.outputs`, ...), so that
a light one (`io.atomic`, `io.outputs`) does not import pandas with it.
"""
