"""Wrong-typed arguments of the Python API get the command line's checks: one
PllswayInputError naming the parameter, never a raw TypeError or a "no" that acts as yes."""

import numpy as np
import pytest

import pllsway
from pllsway.app.fitting import fit_options
from pllsway.errors import PllswayInputError

OPTIONS = [
    ("replicates", "20"), ("replicates", 2.5), ("cop_band", "0.25 1.2"), ("cop_band", (0.3,)),
    ("cop_band", (0.3, float("nan"))), ("seed", -1), ("seed", 1.5), ("seed", True),
    ("fixed", {"tau_d_s": "x"}), ("fixed", [("tau_d_s", 0.2)]), ("bounds", {"A_f": (1,)}),
    ("bounds", {"A_f": "1:2"}), ("refine", "no"), ("refine", 0), ("rho_threshold", "0.3"),
    ("theta_m_rad", 100.0), ("min_amplitude_mm", -1.0), ("lock_surrogates", True),
    ("level", "0.95"), ("lock_alpha", float("inf")), ("ar_method", 3), ("f_q_starts", 0),
]


@pytest.mark.parametrize(("name", "value"), OPTIONS, ids=[f"{n}={v!r}" for n, v in OPTIONS])
def test_a_wrong_option_is_refused_naming_it(name, value):
    with pytest.raises(PllswayInputError) as err:
        fit_options("nls", **{name: value})
    assert err.value.parameter == name, str(err.value)


def test_numbers_of_numpy_are_numbers():
    o = fit_options("nls", replicates=np.int64(20), level=np.float64(0.9), refine=np.bool_(False),
                    cop_band=np.array([0.3, 1.2]), fixed={"tau_d_s": np.float32(0.25)})
    assert (o.replicates, o.level, o.nls.refine, o.cop_band) == (20, 0.9, False, (0.3, 1.2))
    assert type(o.replicates) is int and type(o.nls.fixed["tau_d_s"]) is float


RUN = [("cohort", None, {}), ("out", 123, {}), ("drop_bad_trials", "no", {}),
       ("force", "no", {}), ("resume", "yes", {}), ("jobs", 2.7, {}), ("jobs", 0, {})]


@pytest.mark.parametrize(("name", "value", "extra"), RUN, ids=[f"{n}={v!r}" for n, v, _ in RUN])
def test_a_wrong_argument_of_fit_cohort_is_refused_naming_it(tmp_path, name, value, extra):
    args = {"cohort": tmp_path, **extra, name: value}
    with pytest.raises(PllswayInputError) as err:
        pllsway.fit_cohort(**args)
    assert err.value.parameter == name, str(err.value)
