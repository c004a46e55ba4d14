"""pllsway: the phase-locked-loop model of postural sway under periodic platform motion.

Reference implementation of Schilling & Robinson, "A Phase-Locked Loop Model of the Response
of the Postural Control System to Periodic Platform Motion", IEEE TNSRE 18(3), 2010.
Conventions (units, phase, signs) are in docs/conventions.md.
"""

from .errors import PllswayInputError
from ._version import __version__
from .model.analytic import hold_in_halfwidth_hz, lock_phase, normalized_frequency, residual_phase
from .fit.subject import FitOptions, SubjectData, SubjectFit, TrialData, cohort_table, fit_subject
from .fit.evaluate import Evaluation, evaluate_model
from .fit.paper import Identification, PaperOptions, identify_paper
from .signal.noise import ARNoise, fit_ar, yule_walker
from .model.pll import PLLModel, SimulationResult
from .fit.quiet import QuietAnalysis, analyse_quiet
from .signal.segment import Segmentation, segment_recording
from .signal.sinusoids import Sinusoid, extract_sinusoid
from .fit.measure import LockCriterion, TrialMeasurement, measure_trial

__all__ = [
    "PllswayInputError", "extract_sinusoid", "Sinusoid", "ARNoise", "fit_ar", "yule_walker",
    "PLLModel", "SimulationResult", "lock_phase", "hold_in_halfwidth_hz",
    "normalized_frequency", "residual_phase", "LockCriterion", "TrialMeasurement",
    "measure_trial", "Identification", "PaperOptions", "identify_paper", "Evaluation",
    "evaluate_model", "FitOptions", "SubjectData", "SubjectFit", "TrialData", "fit_subject",
    "cohort_table", "QuietAnalysis", "analyse_quiet", "Segmentation", "segment_recording",
    "__version__",
]
