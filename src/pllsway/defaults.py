"""Defaults and choices of pllsway's options, each with its reason: one home, at the bottom
of the package, so that the command line can show them without importing the numerical
code (``pllsway --help`` imports this module, click and nothing heavy).

Every module that uses one imports it from here, and only from here: no other module
offers them again.
"""

from __future__ import annotations

__all__ = ["DEFAULT_COP_BAND_HZ", "DEFAULT_PLATFORM_BAND_HZ", "AR_METHODS",
           "DEFAULT_MAX_AR_ORDER", "LOCK_TESTS", "DEFAULT_RHO_THRESHOLD", "METHODS",
           "CI_METHODS", "DEFAULT_QUIET_BAND_HZ", "TILT_CONVENTIONS", "DEFAULT_NAME_HZ",
           "REPORT_FORMATS", "DEFAULT_REPORT_FORMATS"]


# -- signal.sinusoids
#: Default search band for CoP sway, Hz. CoP power is dominated by drift below 0.3 Hz
#: (a whole-band search finds the drift instead of the entrained component); the paper's
#: stimuli lie in 0.3-1.1 Hz. The band leaves a small margin on both sides of that range,
#: and stops at 1.2 Hz so that the third harmonic of a distorted response at 0.4 Hz or
#: above (large loop gain: the 2 omega ripple of the multiplier distorts the model's CoP)
#: is not taken for the entrained component.
DEFAULT_COP_BAND_HZ = (0.25, 1.2)
#: Default search band for a platform channel, Hz: the platform signal is clean, so a wide
#: band is safe (tilt protocols go down to 0.1 Hz).
DEFAULT_PLATFORM_BAND_HZ = (0.05, 5.0)

# -- signal.noise
#: AR estimators: the paper's Yule-Walker with AIC, and Burg with a whiteness test.
AR_METHODS = ("yule-walker", "burg")
#: Largest order tried by AIC selection. Sway sampled at 100 Hz has its power below a few
#: Hz; low orders capture that spectrum, and a bound keeps a long record from buying
#: spurious high-order detail.
DEFAULT_MAX_AR_ORDER = 12

# -- fit.lock
#: Lock tests: the paper's criterion, or the p-value against the subject's noise.
LOCK_TESTS = ("paper", "pvalue")
#: Paper's threshold on the CoP's rho_max for phase lock (Results A).
DEFAULT_RHO_THRESHOLD = 0.2

# -- fit.subject
#: Identification methods: the paper's chain (eq. 17-26) and the joint fit of eq. 15.
METHODS = ("paper", "nls")
#: Bootstrap interval methods: the percentile interval (the default) and the bias-corrected one.
CI_METHODS = ("percentile", "bc")

# -- fit.quiet
#: Search band of the QS oscillator, Hz: wider than the CoP default, because on real quiet
#: standing the peak correlation often lies near 0.2-0.3 Hz or above 1.2 Hz (0.2-2 Hz).
DEFAULT_QUIET_BAND_HZ = (0.2, 2.0)

# -- fit.data
#: Sign conventions of a tilting platform's angle: positive raises the toes ("toes-up",
#: dorsiflexion) or lowers them ("toes-down"); "unknown" when the files do not say.
TILT_CONVENTIONS = ("toes-up", "toes-down", "unknown")

# -- app.importer
#: Default pattern for a frequency in a file name: "0.5Hz", "0p75hz", "1hz".
DEFAULT_NAME_HZ = r"(\d+(?:[.p]\d+)?)\s*hz"

# -- app.report
#: The figure files a report can write: PNG (at the report's dpi), SVG, and figures.pdf
#: with every figure a page.
REPORT_FORMATS = ("png", "svg", "pdf")
#: PNG only: each figure is then drawn once (the copy embedded in report.html is resampled
#: from the PNG's picture), where SVG and PDF each draw it again and figures.pdf keeps the
#: report in one process. Ask for them when a figure goes into a paper.
DEFAULT_REPORT_FORMATS = ("png",)
