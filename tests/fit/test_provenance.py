"""What determined each parameter: the paper's F_q identity, and the basis of each method."""

from dataclasses import replace

import numpy as np
import pytest

from pllsway.fit.nls import NLSOptions, identify_nls
from pllsway.fit.paper import identify_paper
from pllsway.fit.provenance import BASES, design_identity_hz

from known_subjects import FS, TRUTHS, subject


@pytest.mark.parametrize("seed", range(20))
def test_paper_f_q_is_the_design_identity_whatever_the_phases(seed, noise_free_subject):
    """Eq. 21-22 on random phases: F_q = sum f^2 / sum f whenever p1 < 0 (docs/trust.md)."""
    _, meas, quiet = noise_free_subject
    rng = np.random.default_rng(seed)
    f = rng.uniform(0.2, 1.2, size=len(meas))
    shuffled = [replace(m, f_platform_hz=float(fi), theta_rad=float(th), locked=True)
                for m, fi, th in zip(meas, f, rng.uniform(-np.pi, np.pi, len(meas)))]
    idn = identify_paper(shuffled, quiet, FS)
    if idn.details["p1_s"] >= 0:  # the sign of p1 is the phases' only say
        assert idn.f_q_hz is None and idn.basis["f_q_hz"] is None
        return
    # the identity is algebraic: equal to rounding (1e-12 relative)
    assert idn.f_q_hz == pytest.approx(float(np.sum(f ** 2) / np.sum(f)), rel=1e-12)
    assert idn.basis["f_q_hz"] == "design" and idn.basis["A_f"] == "design"
    assert idn.basis["tau_d_s"] == "data"


def test_design_identity_of_a_three_frequency_tilt_design():
    # 0.1, 0.2, 0.4 Hz: (0.01 + 0.04 + 0.16) / 0.7 = 0.3 Hz exactly
    assert design_identity_hz([0.1, 0.2, 0.4]) == pytest.approx(0.3, rel=1e-12)


def test_paper_basis_names_every_parameter_and_says_why(noise_free_subject):
    _, meas, quiet = noise_free_subject
    idn = identify_paper(meas, quiet, FS)
    assert set(idn.basis) == {"tau_d_s", "f_q_hz", "A_q_mm", "phi_q_rad", "tau_f_s", "A_f",
                              "g"}
    assert set(idn.basis.values()) <= set(BASES)
    assert idn.basis["A_q_mm"] == "quiet" and idn.basis["tau_f_s"] == "design"
    assert "sum(f^2)/sum(f)" in idn.basis_reason["f_q_hz"]
    assert all(idn.basis_reason[k] for k in idn.basis)


def test_nls_basis_fixed_bound_and_partners():
    truth, trials = TRUTHS[1]
    data = subject(truth, trials)
    from pllsway import measure_trial

    meas = [measure_trial(t.platform, t.cop, FS) for t in data.trials]
    idn = identify_nls(meas, data.quiet, FS, options=NLSOptions(fixed={"tau_d_s": 0.18}))
    assert idn.basis["tau_d_s"] == "fixed" and idn.basis["f_q_hz"] == "data"
    # an F_q bound below the truth (0.75 Hz): the fit ends on it; A_f, measured against
    # F_q (eq. 15), is then undetermined, and so are A_q and g of eq. 23
    idn = identify_nls(meas, data.quiet, FS,
                       options=NLSOptions(bounds={"f_q_hz": (0.3, 0.4)}))
    assert idn.basis["f_q_hz"] == "bound" and idn.f_q_hz == pytest.approx(0.4)
    assert idn.A_f is None and idn.basis["A_f"] is None
    assert "trades off with f_q_hz" in idn.basis_reason["A_f"]
    assert idn.A_q_mm is None and idn.g is None and idn.model is None


def test_an_undetermined_value_never_gets_the_reason_of_how_it_would_be_computed():
    """F_q undetermined (no locked trial): its reason says so, not "eq. 22 crosses zero at
    ... = nan Hz"; the fit's own reason wins where it gave one."""
    from pllsway.fit.provenance import nls_basis, paper_basis

    values = {"tau_d_s": None, "f_q_hz": None, "A_f": None, "A_q_mm": 1.0, "phi_q_rad": 0.1,
              "tau_f_s": 0.2, "g": None}
    basis, why = paper_basis(values, {}, [])
    assert basis["f_q_hz"] is None and "crosses zero" not in why["f_q_hz"]
    assert "nan" not in " ".join(why.values())
    basis, why = nls_basis(values, {"undetermined_reasons": {"g": "eq. 23 is singular"}}, {})
    assert basis["tau_d_s"] is None and "fitted" not in why["tau_d_s"]
    assert why["g"] == "eq. 23 is singular"


def test_the_quiet_sinusoid_at_an_f_q_on_a_bound_is_not_the_quiet_record_s():
    from pllsway.fit.provenance import nls_basis

    values = {"tau_d_s": 0.2, "f_q_hz": 1.5, "A_f": 8.0, "A_q_mm": None, "phi_q_rad": 0.1,
              "tau_f_s": 0.2, "g": None}
    basis, why = nls_basis(values, {"at_bounds": {"f_q_hz": "upper"}}, {})
    assert basis["f_q_hz"] == "bound" and basis["phi_q_rad"] == "bound"
    assert "bound" in why["phi_q_rad"]
