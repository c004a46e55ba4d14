"""A subject's records as arrays (`pllsway.fit.data`): the platform unit shared by a
subject's trials, the tilt conventions of docs/conventions.md "Tilting platforms" and
docs/trust.md (a toes-down tilt is negated to toes-up, and says so; `phase_reference`), and
what a fit refuses of a `SubjectData` built by hand (the dataclasses check nothing
themselves: the readers and the fit's measurement do)."""

from dataclasses import FrozenInstanceError

import numpy as np
import pytest

from pllsway.errors import PllswayInputError
from pllsway.fit.data import SubjectData, TrialData, phase_reference, toes_up
from pllsway.fit.subject import estimate_subject

FS = 100.0


def trial(name="a", unit="mm", n=200, f=0.5):
    t = np.arange(n) / FS
    return TrialData(name=name, platform=2.0 * np.sin(2 * np.pi * f * t),
                     cop=0.5 * np.cos(2 * np.pi * f * t), platform_unit=unit)


def subject(*trials, **metadata):
    return SubjectData(subject="S1", fs=FS, quiet=np.linspace(-1, 1, 300), trials=trials,
                       metadata=metadata, notes=("read from a folder",))


# -- the records


def test_trial_is_translation_in_mm_by_default():
    t = TrialData(name="1", platform=np.zeros(3), cop=np.zeros(3))
    assert t.platform_unit == "mm"


def test_records_are_frozen():
    with pytest.raises(FrozenInstanceError):
        trial().platform_unit = "deg"
    with pytest.raises(FrozenInstanceError):
        subject(trial()).fs = 200.0


@pytest.mark.parametrize("units, unit", [((), "mm"), (("mm", "mm"), "mm"),
                                         (("deg", "deg", "deg"), "deg")])
def test_platform_unit_is_the_trials_shared_unit(units, unit):
    assert subject(*[trial(str(i), u) for i, u in enumerate(units)]).platform_unit == unit


def test_mixed_platform_units_are_refused_naming_the_subject():
    with pytest.raises(PllswayInputError, match=r"subject 'S1': trials mix platform units "
                                                r"\['deg', 'mm'\]"):
        _ = subject(trial("a", "mm"), trial("b", "deg")).platform_unit


def test_an_unknown_platform_unit_is_refused():
    with pytest.raises(PllswayInputError, match="one unit \\(mm or deg\\)"):
        _ = subject(trial("a", "cm")).platform_unit


# -- tilt conventions


@pytest.mark.parametrize("metadata, convention", [
    ({"tilt_convention": "toes-up"}, "toes-up"),
    ({"tilt_convention": "toes-down"}, "toes-down"),
    ({"tilt_convention": "unknown"}, "unknown"),
    ({}, "unknown"),  # not stated
    ({"tilt_convention": "toes_up"}, "unknown"),  # not one of the three
])
def test_a_tilts_convention_comes_from_the_metadata(metadata, convention):
    assert subject(trial(unit="deg"), **metadata).tilt_convention == convention


def test_a_translation_has_no_tilt_convention():
    assert subject(trial(unit="mm"), tilt_convention="toes-down").tilt_convention is None


def test_toes_down_is_negated_to_toes_up():
    down = subject(trial("a", "deg"), trial("b", "deg", f=0.8), tilt_convention="toes-down",
                   label="x")
    up = toes_up(down)
    for t0, t1 in zip(down.trials, up.trials):
        np.testing.assert_array_equal(t1.platform, -t0.platform)  # negation is exact
        np.testing.assert_array_equal(t1.cop, t0.cop)  # the CoP keeps its sign
        assert (t1.name, t1.platform_unit) == (t0.name, "deg")
    assert up.tilt_convention == "toes-up"
    assert up.metadata == {"tilt_convention": "toes-up", "tilt_negated": True, "label": "x"}
    assert up.notes[0] == "read from a folder" and len(up.notes) == 2
    assert "toes-down" in up.notes[1] and "toes-up" in up.notes[1]
    np.testing.assert_array_equal(up.quiet, down.quiet)
    assert (up.subject, up.fs) == (down.subject, down.fs)


def test_negating_the_tilt_turns_its_phase_by_half_a_turn():
    """The opposite sign shifts every phase by 180 deg (docs/trust.md): the platform's
    least-squares phase at its frequency, before and after."""
    down = subject(trial("a", "deg", n=400, f=0.5), tilt_convention="toes-down")
    up = toes_up(down)
    t = np.arange(400) / FS
    basis = np.column_stack([np.cos(2 * np.pi * 0.5 * t), np.sin(2 * np.pi * 0.5 * t)])

    def phase(u):  # of u = R cos(w t + phi) = c cos(w t) + s sin(w t), least squares
        c, s = np.linalg.lstsq(basis, u, rcond=None)[0]
        return np.arctan2(-s, c)

    turn = phase(up.trials[0].platform) - phase(down.trials[0].platform)
    assert abs(np.angle(np.exp(1j * turn))) == pytest.approx(np.pi, abs=1e-9)  # rounding


def test_toes_up_leaves_the_original_as_it_was():
    down = subject(trial("a", "deg"), tilt_convention="toes-down")
    before = down.trials[0].platform.copy()
    toes_up(down)
    np.testing.assert_array_equal(down.trials[0].platform, before)
    assert down.metadata == {"tilt_convention": "toes-down"}


@pytest.mark.parametrize("unit, metadata", [
    ("deg", {"tilt_convention": "toes-up"}), ("deg", {"tilt_convention": "unknown"}),
    ("deg", {}), ("mm", {"tilt_convention": "toes-down"}),
])
def test_toes_up_leaves_everything_else_unchanged(unit, metadata):
    data = subject(trial(unit=unit), **metadata)
    assert toes_up(data) is data


def test_toes_up_twice_is_toes_up_once():
    once = toes_up(subject(trial(unit="deg"), tilt_convention="toes-down"))
    assert toes_up(once) is once


def test_phase_reference_of_a_translation():
    text = phase_reference("mm")
    assert text.startswith("platform displacement, positive anterior")
    assert "translating platform" in text and "toes" not in text


@pytest.mark.parametrize("convention", ["toes-up", "toes-down"])
def test_phase_reference_of_a_tilt_of_known_sign(convention):
    text = phase_reference("deg", convention)
    assert text.startswith("platform tilt angle, positive raises the toes")
    assert "180 deg" in text and "unknown" not in text


@pytest.mark.parametrize("convention", ["unknown", None])
def test_phase_reference_of_a_tilt_of_unknown_sign(convention):
    text = phase_reference("deg", convention)
    assert text.startswith("platform tilt angle, sign convention unknown")
    assert "180 deg" in text


# -- what a fit refuses of records built by hand


def fit_input(**change):
    """A plain subject: 20 s trial at 0.5 Hz, 30 s of quiet standing."""
    rng = np.random.default_rng(3)
    t = np.arange(2000) / FS
    kw = dict(subject="S1", fs=FS, quiet=rng.normal(0, 0.3, 3000), trials=(TrialData(
        "a", np.sin(2 * np.pi * 0.5 * t), 0.5 * np.cos(2 * np.pi * 0.5 * t)
        + rng.normal(0, 0.1, t.size)),))
    kw.update(change)
    return SubjectData(**kw)


def test_a_fit_refuses_platform_and_cop_of_unequal_lengths():
    t = fit_input().trials[0]
    data = fit_input(trials=(TrialData("a", t.platform, t.cop[:-5]),))
    with pytest.raises(PllswayInputError, match=r"platform \(2000 samples\) and cop \(1995\) "
                                                r"differ in length"):
        estimate_subject(data)


@pytest.mark.parametrize("where", ["platform", "cop"])
def test_a_fit_refuses_nan_in_a_trial_naming_the_signal(where):
    t = fit_input().trials[0]
    bad = getattr(t, where).copy()
    bad[1234] = np.nan
    data = fit_input(trials=(TrialData("a", **{"platform": t.platform, "cop": t.cop,
                                                where: bad}),))
    with pytest.raises(PllswayInputError, match=rf"^{where} holds 1 NaN/Inf value\(s\), the "
                                                r"first at sample 1234$"):
        estimate_subject(data)


@pytest.mark.parametrize("fs", [np.nan, np.inf, 0.0, -100.0])
def test_a_fit_refuses_a_non_finite_or_non_positive_rate_naming_fs(fs):
    with pytest.raises(PllswayInputError, match="sampling rate") as info:
        estimate_subject(fit_input(fs=fs))
    assert info.value.parameter == "fs"


def test_a_fit_refuses_a_subject_without_trials():
    with pytest.raises(PllswayInputError, match="subject 'S1' has no trial to fit"):
        estimate_subject(fit_input(trials=()))


def test_a_fit_refuses_nan_in_the_quiet_record_naming_it():
    quiet = fit_input().quiet.copy()
    quiet[2999] = np.nan
    with pytest.raises(PllswayInputError, match=r"quiet.* 1 NaN/Inf value\(s\), the first at "
                                                r"sample 2999"):
        estimate_subject(fit_input(quiet=quiet))
