"""pllsway: the phase-locked-loop model of postural sway under periodic platform motion.

Reference implementation of Schilling & Robinson, "A Phase-Locked Loop Model of the Response
of the Postural Control System to Periodic Platform Motion", IEEE TNSRE 18(3), 2010.
Conventions (units, phase, signs) are in docs/conventions.md.
"""

from ._version import __version__
from .errors import PllswayInputError
from .fit.bootstrap import BootstrapResult, bootstrap_fit
from .fit.data import SubjectData, TrialData
from .fit.evaluate import Evaluation, evaluate_model
from .fit.lock import LockCriterion, lock_pvalue
from .fit.measure import TrialMeasurement, measure_trial
from .fit.paper import Identification, PaperOptions, identify_paper
from .fit.pipeline import fit_subject
from .fit.quiet import QuietAnalysis, analyse_quiet
from .fit.subject import FitOptions, SubjectFit, estimate_subject
from .model.analytic import hold_in_halfwidth_hz, lock_phase, normalized_frequency, residual_phase
from .model.pll import PLLModel, SimulationResult
from .signal.noise import ARNoise, fit_ar, yule_walker
from .signal.segment import Segmentation, segment_recording
from .signal.sinusoids import Sinusoid, extract_sinusoid
from .study.table import cohort_table

__all__ = [
    "PllswayInputError", "extract_sinusoid", "Sinusoid", "ARNoise", "fit_ar", "yule_walker",
    "PLLModel", "SimulationResult", "lock_phase", "hold_in_halfwidth_hz",
    "normalized_frequency", "residual_phase", "LockCriterion", "TrialMeasurement",
    "measure_trial", "Identification", "PaperOptions", "identify_paper", "Evaluation",
    "evaluate_model", "FitOptions", "SubjectData", "SubjectFit", "TrialData", "fit_subject",
    "estimate_subject",
    "cohort_table", "bootstrap_fit", "BootstrapResult", "lock_pvalue", "QuietAnalysis",
    "analyse_quiet", "Segmentation", "segment_recording",
    "__version__",
]
