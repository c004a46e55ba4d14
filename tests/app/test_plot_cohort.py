"""`pllsway.app.plot_cohort`: Fig. 7, 8 and 9 draw the locked trials they are given. Fig. 7
the measured and model phases against lambda with their least-squares lines; Fig. 8 the
gain B/A in mm/mm or mm/deg, never both on one axis; Fig. 9 the residual phase
theta + 360 f tau_d (deg) of each subject with its own tau_d, a series per shared frequency,
and a panel that says why when no tau_d is known."""

from types import SimpleNamespace

import matplotlib
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest

from pllsway.app.plot_cohort import (
    DESIGN_LAMBDA,
    plot_gain,
    plot_phase_vs_lambda,
    plot_residual_phase,
)

matplotlib.use("Agg")


def trials(f, A, *, unit="mm", subject="s", locked=None, theta=None, lam=None):
    n = len(f)
    lam = np.linspace(-0.9, 0.9, n) if lam is None else np.asarray(lam, float)
    return pd.DataFrame({
        "subject": subject, "f_platform_hz": f, f"A_platform_{unit}": A,
        "locked": [True] * n if locked is None else locked,
        "theta_deg": 10 * lam - 50 if theta is None else theta,
        "theta_model_deg": 12 * lam - 45, "lambda": lam,
        "B_mm": 2.0 * np.asarray(A, float), "B_model_mm": np.linspace(1.0, 2.0, n)})


def points(ax, marker):
    return [ln for ln in ax.lines if ln.get_linestyle() == "None" and ln.get_marker() == marker]


def labelled(ax, text):
    return [ln for ln in ax.lines if text in ln.get_label()]


def test_fig7_draws_the_locked_trials_and_their_lines():
    df = trials([0.3, 0.4, 0.5, 0.6], [1.0] * 4, locked=[True, True, True, False],
                lam=[-0.6, 0.0, 0.6, 0.9])
    fig, ax = plt.subplots()
    assert plot_phase_vs_lambda(df, ax=ax) is fig
    (data,) = points(ax, "o")
    (model,) = points(ax, "x")
    # the unlocked trial (lambda 0.9) is left out
    np.testing.assert_array_equal(data.get_xydata(), [[-0.6, -56.0], [0.0, -50.0], [0.6, -44.0]])
    np.testing.assert_allclose(model.get_ydata(), [-52.2, -45.0, -37.8], rtol=1e-12)
    assert "(3 locked trials)" in data.get_label()
    # theta = 10 lambda - 50 exactly: the least-squares line is that line, r^2 = 1
    slope, icpt, r2 = fig.stats["CoP"]
    assert (slope, icpt, r2) == pytest.approx((10.0, -50.0, 1.0), abs=1e-9)  # rounding only
    (line,) = labelled(ax, "CoP least-squares line")
    np.testing.assert_allclose(line.get_xydata(), [[-0.6, -56.0], [0.6, -44.0]], atol=1e-9)
    assert "r$^2$ = 1.00" in line.get_label()
    assert ax.get_ylabel() == r"phase shift $\theta$ (deg)"


def test_fig7_marks_the_design_lambda_only_for_two_trials_or_more():
    assert DESIGN_LAMBDA == pytest.approx(-np.sqrt(0.5), rel=1e-15)  # -sin 45 deg
    lam = [DESIGN_LAMBDA, 0.0, 0.5]
    ax = plot_phase_vs_lambda(trials([0.3, 0.5, 0.7], [1.0] * 3, lam=lam)).axes[0]
    assert not labelled(ax, "placed there by the A_f rule")
    two = pd.concat([trials([0.3, 0.5], [1.0] * 2, lam=lam[:2]),
                     trials([0.2, 0.4], [2.0] * 2, subject="t", lam=[DESIGN_LAMBDA, 0.3])])
    ax = plot_phase_vs_lambda(two).axes[0]
    (vline,) = labelled(ax, "2 trials placed there by the A_f rule")
    assert set(vline.get_xdata()) == {DESIGN_LAMBDA}


def test_fig7_without_model_values_notes_it_and_draws_the_data():
    df = trials([0.3, 0.4, 0.5], [1.0] * 3)
    df["theta_model_deg"] = np.nan
    fig = plot_phase_vs_lambda(df)
    ax = fig.axes[0]
    assert len(points(ax, "o")) == 1 and not points(ax, "x")
    assert "PLL model: no values (its parameters are undetermined)" in [
        t.get_text() for t in ax.texts]
    assert all(np.isnan(fig.stats["PLL"]))


def test_fig8_gain_is_B_over_A_in_the_platform_unit():
    df = trials([0.2, 0.3, 0.4], [1.0, 2.0, 4.0], unit="deg")
    df["B_mm"] = [3.0, 3.0, 3.0]
    fig, ax = plt.subplots()
    assert plot_gain(df, ax=ax) is fig
    (data,) = points(ax, "o")
    np.testing.assert_allclose(data.get_xydata(), [[0.2, 3.0], [0.3, 1.5], [0.4, 0.75]],
                               rtol=1e-15)
    assert ax.get_ylabel() == r"gain $\gamma = B/A$ (mm/deg)"
    assert ax.get_title() == "Fig. 8: amplitude gain (deg platform)"
    assert ax.get_xlabel() == "platform frequency (Hz)"


def test_fig8_on_one_given_axes_never_mixes_mm_and_deg():
    both = pd.concat([trials([0.2, 0.3], [1.0, 2.0], unit="deg", subject="t"),
                      trials([0.5, 0.6, 0.7], [1.0, 1.0, 1.0], subject="m")],
                     ignore_index=True)
    fig, ax = plt.subplots()
    plot_gain(both, ax=ax)
    (data,) = points(ax, "o")
    unit = ax.get_ylabel().split("/")[-1].rstrip(")")
    expect = {"deg": [0.2, 0.3], "mm": [0.5, 0.6, 0.7]}[unit]
    np.testing.assert_array_equal(data.get_xdata(), expect)  # one unit's trials only
    other = {"deg": "mm", "mm": "deg"}[unit]
    left_out = {"deg": 2, "mm": 3}[other]
    notes = [t.get_text() for t in ax.texts]
    assert any(n.startswith(f"{left_out} locked trial(s) in {other} not drawn") for n in notes)


def test_fig8_of_unlocked_trials_says_why():
    fig = plot_gain(trials([0.3, 0.5], [1.0, 1.0], locked=["false", "false"]))
    assert fig.empty_reason == "no locked trial: nothing the model describes"
    assert not fig.axes[0].lines


def test_fig9_residual_phase_uses_each_subjects_own_delay():
    a = trials([0.25, 0.25, 0.25], [1.0, 2.0, 3.0], subject="a", theta=[-60.0, -70.0, -80.0])
    b = trials([0.25, 0.5], [1.5, 1.0], subject="b", theta=[-100.0, -170.0])
    df = pd.concat([a, b], ignore_index=True)
    fig, ax = plt.subplots()
    assert plot_residual_phase(df, {"a": 0.5, "b": 1.0}, ax=ax) is fig
    # theta + 360 f tau_d: a at 0.25 Hz: +45 deg; b: +90 deg at 0.25 Hz, +180 at 0.5 Hz
    (shared,) = labelled(ax, "0.25 Hz (4 trials)")
    np.testing.assert_allclose(shared.get_xydata(), [[1.0, -15.0], [2.0, -25.0], [3.0, -35.0],
                                                     [1.5, -10.0]], atol=1e-12)
    (lone,) = labelled(ax, "frequencies with one trial (1)")
    np.testing.assert_allclose(lone.get_xydata(), [[1.0, 10.0]], atol=1e-12)  # wrapped
    assert set(fig.stats) == {0.25}
    assert ax.get_xlabel() == "platform amplitude A (mm)"


def test_fig9_takes_the_delays_from_a_cohort_fits_table():
    df = trials([0.5, 0.5, 0.5], [1.0, 2.0, 3.0], subject="a", theta=[-80.0, -90.0, -100.0])
    fit = SimpleNamespace(trials=df, table=pd.DataFrame({"tau_d_s": [0.25]}, index=["a"]))
    ax = plot_residual_phase(fit).axes[0]
    (series,) = labelled(ax, "0.5 Hz (3 trials)")
    np.testing.assert_allclose(series.get_ydata(), [-35.0, -45.0, -55.0], atol=1e-12)
    # the three points lie on a line of slope -10 deg per mm
    (line,) = labelled(ax, "0.5 Hz line")
    (x0, y0), (x1, y1) = line.get_xydata()
    assert (y1 - y0) / (x1 - x0) == pytest.approx(-10.0, rel=1e-9)  # rounding only


def test_fig9_needs_delays_unless_given_a_cohort_fit():
    with pytest.raises(TypeError, match="tau_d_by_subject is needed"):
        plot_residual_phase(trials([0.5], [1.0]))


def test_fig9_without_a_delay_says_why():
    fig = plot_residual_phase(trials([0.5, 0.5], [1.0, 2.0], subject="a"), {"a": None})
    ax = fig.axes[0]
    assert fig.empty_reason == "no locked trial with a determined tau_d"
    assert not ax.lines and fig.stats == {}


def test_a_line_through_equal_gains_says_its_r2_is_undefined():
    # B/A the same at every frequency: ss_tot = 0 and r^2 = 1 - 0/0
    fig, ax = plt.subplots()
    plot_gain(trials([0.5, 0.6, 0.7], [1.0, 1.0, 1.0]), ax=ax)
    labels = [line.get_label() for line in ax.lines]
    assert any("r$^2$ undefined" in lab for lab in labels)
    assert not any("nan" in lab for lab in labels)


def test_level_responses_draw_each_levels_gain_and_phase():
    import pandas as pd

    from pllsway.app.plot_cohort import plot_level_responses

    table = pd.DataFrame({
        "level": ["a", "a", "b", "b"], "f_hz": [0.3, 0.5, 0.3, 0.5],
        "gain": [1.0, 2.0, 1.5, 3.0], "gain_lo": [0.8, 1.6, 1.2, float("nan")],
        "gain_hi": [1.2, 2.4, 1.8, float("nan")], "phase_deg": [-10.0, -40.0, -20.0, -60.0],
        "phase_lo_deg": [-15, -45, -25, -65], "phase_hi_deg": [-5, -35, -15, -55],
        "n": [4, 4, 4, 4]})
    fig = plot_level_responses(table, by="condition", unit="mm")
    gain_ax, phase_ax = fig.axes[:2]
    drawn = sorted(tuple(line.get_ydata()) for line in gain_ax.get_lines()
                   if len(line.get_ydata()) == 2)
    assert (1.0, 2.0) in drawn and (1.5, 3.0) in drawn
    phases = sorted(tuple(line.get_ydata()) for line in phase_ax.get_lines()
                    if len(line.get_ydata()) == 2 and line.get_ydata()[0] != 0)
    assert (-10.0, -40.0) in phases and (-20.0, -60.0) in phases
    assert "mm/mm" in gain_ax.get_ylabel()
    assert any("no interval" in t.get_text() for t in phase_ax.texts)  # b at 0.5 Hz has none
