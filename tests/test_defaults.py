"""The defaults and choices of pllsway.defaults are the ones every layer uses: what
``pllsway fit --help`` shows is what the library does when given nothing."""

import click
import pytest

from pllsway import defaults
from pllsway.cli.main import fit as fit_command
from pllsway.fit.subject import FitOptions
from pllsway.options import FIT_OPTIONS

#: Flags whose command-line default differs from the library's on purpose: the method-
#: dependent ones (None: chosen by the method), and the replicates that --ci switches on
#: (the library's 0 means no intervals).
_ON_PURPOSE = {"lock_test", "ar_method", "replicates"}


def _flag_defaults() -> dict:
    return {opt: p for p in fit_command.params for opt in p.opts}


@pytest.mark.parametrize("o", [o for o in FIT_OPTIONS
                               if o.flag and o.name not in _ON_PURPOSE
                               and o.part != "nls"], ids=lambda o: o.name)
def test_the_fit_command_shows_the_library_default(o):
    library = FitOptions()
    value = getattr(getattr(library, o.part) if o.part else library, o.name)
    shown = _flag_defaults()[o.flag].default
    assert (tuple(shown) if isinstance(value, tuple) else shown) == value


def test_the_refinement_is_on_by_default_in_both():
    assert FitOptions().nls.refine is True and _flag_defaults()["--refine"].default is True


def test_the_method_dependent_defaults_are_chosen_by_the_method():
    paper, nls = FitOptions(method="paper"), FitOptions(method="nls")
    assert (paper.lock_test, paper.ar_method) == ("paper", "yule-walker")  # as published
    assert (nls.lock_test, nls.ar_method) == ("pvalue", "burg")
    assert {_flag_defaults()[f].default for f in ("--lock-test", "--ar-method")} == {None}


@pytest.mark.parametrize("flag, choices", [("--method", defaults.METHODS),
                                           ("--ar-method", defaults.AR_METHODS),
                                           ("--lock-test", defaults.LOCK_TESTS),
                                           ("--ci-method", defaults.CI_METHODS)])
def test_the_fit_command_offers_the_library_choices(flag, choices):
    kind = _flag_defaults()[flag].type
    assert isinstance(kind, click.Choice) and tuple(kind.choices) == tuple(choices)


def test_bands_are_ordered_and_positive():
    for band in (defaults.DEFAULT_COP_BAND_HZ, defaults.DEFAULT_PLATFORM_BAND_HZ,
                 defaults.DEFAULT_QUIET_BAND_HZ):
        assert 0 < band[0] < band[1]
    # the CoP band holds the paper's stimuli (0.3-1.1 Hz) and stops below 3 x 0.4 Hz + a
    # margin, the third harmonic of the lowest distorted response (the module's reason)
    lo, hi = defaults.DEFAULT_COP_BAND_HZ
    assert lo < 0.3 and 1.1 < hi <= 1.2


def test_every_default_is_offered_from_one_place():
    assert set(defaults.__all__) == {n for n in vars(defaults)
                                     if n.isupper() and not n.startswith("_")}
    assert set(defaults.DEFAULT_REPORT_FORMATS) <= set(defaults.REPORT_FORMATS)
