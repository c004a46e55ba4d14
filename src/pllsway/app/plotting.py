"""Figures of the paper (Fig. 1, 3, 5-10) and the capture-range map.

Every function takes results (and ``ax=None``) and returns the matplotlib Figure. Trial
tables are the rows of trials.csv (dicts or a pandas DataFrame with those columns), or a fit
(`SubjectFit`, `CohortFit`), and may hold a ``subject`` column for the cohort figures. Plot
functions never simulate: the results they draw come from the model and fit layers (the
curves of eq. 15 and eq. 23 are closed forms).

What every figure does (`pllsway.app.figstyle` has the colours and the file writers):

* axes are labelled with their units; the platform's unit (mm for a translating platform,
  deg for a tilting one) is read from the trials.csv column ``A_platform_mm`` or
  ``A_platform_deg``, and cohorts with both units get one panel per unit;
* measured values are markers: filled where the trial locked, hollow where it did not, and
  the legend counts each; the model's values at the trials (simulated) are crosses; the
  model's closed form is a line inside eq. 16's hold-in range, where it predicts a lock,
  and the range itself a bar of the same colour along the bottom (outside it there is no
  steady phase or amplitude to draw);
* legends stand beside the axes, where they hide no data;
* a figure with nothing to draw says why in its panel (no locked trial, no model);
* trials are named by their frequency in Hz.

matplotlib is imported here and by the report; the backend is left to the caller (the
command line picks Agg, a notebook keeps its own).
"""

from __future__ import annotations

from .figstyle import figure_bytes, pdf_bytes
from .plot_cohort import plot_gain, plot_phase_vs_lambda, plot_residual_phase
from .plot_model import plot_capture_map, plot_dual_frequency
from .plot_subject import (
                           plot_amplitude_vs_frequency,
                           plot_extraction,
                           plot_phase_vs_frequency,
                           plot_simulation,
                           plot_smoothed_frequency,
)
from .trial_table import amplitude_column, frequency_groups, locked_mask, platform_unit

__all__ = ["plot_simulation", "plot_extraction", "plot_smoothed_frequency",
           "plot_phase_vs_frequency", "plot_amplitude_vs_frequency", "plot_phase_vs_lambda",
           "plot_gain", "plot_residual_phase", "plot_dual_frequency", "plot_capture_map",
           "locked_mask", "amplitude_column", "platform_unit", "frequency_groups",
           "figure_bytes", "pdf_bytes"]
