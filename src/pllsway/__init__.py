"""pllsway: the phase-locked-loop model of postural sway under periodic platform motion.

Reference implementation of Schilling & Robinson, "A Phase-Locked Loop Model of the Response
of the Postural Control System to Periodic Platform Motion", IEEE TNSRE 18(3), 2010.
Conventions (units, phase, signs) are in docs/conventions.md.

The whole pipeline is here, each name loaded on first use (``import pllsway`` itself loads
only numpy):

- a cohort: `read_cohort`, `describe_file` (what a lab file holds), `import_recording`
  (into memory) and `import_subject` (into a cohort folder, as ``pllsway import``),
  `fit_cohort` (a `CohortFit`), `read_fit`;
- one subject: `fit_subject` (a `SubjectFit`), `analyse_quiet`;
- the model: `PLLModel` (``.simulate`` gives a `SimulationResult`), `lock_phase`,
  `hold_in_halfwidth_hz`, `capture_map`, `dual_frequency_response`;
- the signal steps: `extract_sinusoid` (eq. 5-10), `fit_ar` (eq. 3-4), `segment_recording`;
- public recordings: `datasets` (`datasets.fetch`, `datasets.path`);
- designing an experiment: `predict_precision`, `optimize_protocol`, `next_trial`,
  `prior_from_quiet`
  (``pllsway.design``);
- figures: `plotting` (every function takes results and ``ax=None``, returns the Figure);
  the report of a fit folder: `build_report` (what ``pllsway report`` writes).
"""

from ._version import __version__
from .errors import PllswayInputError

#: Public names, by the module that holds them (imported when first used).
_LAZY = {
    "app.fitting": ("fit_cohort", "fit_subject", "fit_options"),
    "app.results": ("read_fit", "CohortFit", "SubjectFit"),
    "app.report": ("build_report",),
    "app.design": ("predict_precision", "optimize_protocol", "next_trial", "prior_from_quiet",
                   "Precision", "Prior"),
    "io.cohort": ("read_cohort", "Cohort"),
    "app.importer": ("import_recording", "import_subject", "ImportOptions", "ImportReport"),
    "app.describe": ("describe_file", "FileDescription"),
    "io.delimited": ("DelimitedOptions",),
    "fit.bootstrap": ("BootstrapResult", "bootstrap_fit"),
    "fit.data": ("SubjectData", "TrialData"),
    "fit.evaluate": ("Evaluation", "evaluate_model"),
    "fit.lock": ("LockCriterion", "lock_pvalue"),
    "fit.measure": ("TrialMeasurement", "measure_trial"),
    "fit.paper": ("Identification", "PaperOptions", "identify_paper"),
    "fit.nls": ("NLSOptions",),
    "fit.pipeline": ("estimate_with_intervals",),
    "fit.quiet": ("QuietAnalysis", "analyse_quiet"),
    "fit.subject": ("FitOptions", "SubjectEstimate", "estimate_subject"),
    "model.analytic": ("hold_in_halfwidth_hz", "lock_phase", "normalized_frequency",
                       "residual_phase"),
    "model.capture": ("capture_map", "CaptureMap"),
    "model.dual": ("dual_frequency_response",),
    "model.pll": ("PLLModel", "SimulationResult"),
    "signal.noise": ("ARNoise", "fit_ar", "yule_walker", "burg"),
    "signal.segment": ("Segmentation", "segment_recording"),
    "signal.sinusoids": ("Sinusoid", "extract_sinusoid"),
    "study.synth": ("synthesize_subject", "SubjectSpec"),
    "study.table": ("cohort_table",),
}
_WHERE = {name: mod for mod, names in _LAZY.items() for name in names}
#: Modules offered as attributes: ``pllsway.plotting``, ``pllsway.datasets``,
#: ``pllsway.design``.
_MODULES = {"plotting": "app.plotting", "datasets": "io.datasets", "design": "app.design"}

__all__ = ["__version__", "PllswayInputError", *_WHERE, *_MODULES]


def __getattr__(name):
    import importlib

    if name in _WHERE:
        value = getattr(importlib.import_module(f".{_WHERE[name]}", __name__), name)
    elif name in _MODULES:
        value = importlib.import_module(f".{_MODULES[name]}", __name__)
    else:
        raise AttributeError(f"module 'pllsway' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(__all__))
