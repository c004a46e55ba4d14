"""The application: cohort runs (pool, Dask, resume), lab-file import, plots and the report.

The only layer that imports matplotlib, tqdm and the file formats together.
"""
