"""The one parameter list: what derives from it matches the model and the paper's Table I."""

from dataclasses import fields

import pytest

from pllsway.fit.paper import Identification
from pllsway.model.pll import PLLModel
from pllsway.parameters import (
    PARAMETERS,
    interval_keys,
    model_keys,
    parameter,
    table_interval_keys,
    table_keys,
)
from pllsway.study.table import TABLE_COLUMNS

#: The paper's Table I, column by column (tau_d, F_q, A_q, T_f, A_f, Lock %, E_theta, E_a).
PAPER_TABLE_I = ("tau_d", "F_q", "A_q", "T_f", "A_f", "Lock", "E_theta", "E_a")


def test_model_keys_are_the_fields_of_the_model_and_of_an_identification():
    model_fields = [f.name for f in fields(PLLModel) if not f.name.startswith("ar_")]
    ident_fields = [f.name for f in fields(Identification)]
    assert list(model_keys()) == model_fields
    assert all(k in ident_fields for k in model_keys())


def test_table_i_has_the_papers_columns_in_order():
    assert tuple(parameter(k).symbol for k in table_keys()) == PAPER_TABLE_I
    assert TABLE_COLUMNS == ("subject",) + table_keys()


def test_intervals_are_for_quantities_a_replicate_estimates():
    assert set(table_interval_keys()) <= set(interval_keys())
    # lock % is the data's, not an estimate; phi_q and g have no interval
    assert not {"lock_pct", "phi_q_rad", "g"} & set(interval_keys())
    # tau_f follows from the stimulus design (eq. 17): an interval in model.json only
    assert "tau_f_s" in interval_keys() and "tau_f_s" not in table_interval_keys()


def test_every_key_names_its_unit():
    suffix = {"s": "_s", "Hz": "_hz", "mm": "_mm", "rad": "_rad", "deg": "_deg", "%": "_pct"}
    for p in PARAMETERS:
        if p.unit in suffix:
            assert p.key.endswith(suffix[p.unit]), p.key


def test_an_unknown_key_names_the_known_ones():
    with pytest.raises(KeyError, match="'tau_x' is not a pllsway parameter; known: tau_d_s"):
        parameter("tau_x")
