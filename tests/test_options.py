"""The one description of a fit's options: the keywords, the fields, model.json's keys and
the flags of ``pllsway fit`` all come from `pllsway.options.FIT_OPTIONS`."""

import json
from dataclasses import fields
from pathlib import Path

from pllsway.cli.main import fit as fit_command
from pllsway.cli.options import FLAGS
from pllsway.fit.subject import FitOptions
from pllsway.options import FIT_OPTIONS, OPTION_NAMES, option, options_of


def test_each_option_is_a_field_of_its_part():
    parts = {"": FitOptions(), "lock": FitOptions().lock, "paper": FitOptions().paper,
             "nls": FitOptions().nls}
    for o in FIT_OPTIONS:
        assert o.name in {f.name for f in fields(parts[o.part])}, o


def test_model_json_records_every_option_under_its_key_in_order():
    d = FitOptions(method="nls", lock_surrogates=50, replicates=40).to_dict()
    # the published order: the options of a model.json written before the table existed
    golden = Path(__file__).parent / "golden" / "nls20" / "S1" / "model.json"
    published = json.loads(golden.read_text(encoding="utf-8"))["options"]
    assert list(d) == list(published)
    assert list(d["nls"]) == list(published["nls"])
    top = [o.key for o in FIT_OPTIONS if o.part != "nls"]
    # the derived entry lock_null stands before the surrogates, the nls part is nested
    assert [k for k in d if k not in ("lock_null", "nls")] == top
    assert list(d).index("lock_null") == list(d).index("lock_surrogates") - 1
    assert set(d["nls"]) == {o.key for o in options_of("nls")}
    assert (d["lock_null"], d["lock_surrogates"], d["bootstrap_replicates"]) == \
        ("surrogates", 50, 40)
    assert d["lock_rho_threshold"] == FitOptions().lock.rho_threshold  # one name, three forms


def test_every_flag_is_an_option_of_the_fit_command_and_says_the_errors():
    flags = {opt for p in fit_command.params for opt in p.opts}
    for o in FIT_OPTIONS:
        if o.flag is not None:
            assert o.flag in flags, o
            assert FLAGS[o.name] == o.flag
    assert option("rho_threshold").flag == "--rho-threshold"
    assert option("rho_threshold").key == "lock_rho_threshold"


def test_the_keywords_are_every_option_but_the_method():
    assert set(OPTION_NAMES) == {o.name for o in FIT_OPTIONS} - {"method"}


def test_a_flag_is_its_keyword_with_hyphens():
    # the names a user types agree: keyword rho_threshold, flag --rho-threshold; the two
    # options given once per KEY=VALUE (fixed, bounds) have singular flags
    singular = {"fixed": "--fix", "bounds": "--bound"}
    for o in FIT_OPTIONS:
        if o.flag is not None:
            assert o.flag == singular.get(o.name, "--" + o.name.replace("_", "-")), o


def test_the_key_model_json_records_is_accepted_as_the_keyword():
    from pllsway.app.fitting import fit_options
    assert fit_options("paper", lock_rho_threshold=0.4).lock.rho_threshold == 0.4
    assert fit_options("nls", bootstrap_replicates=30).replicates == 30
    assert fit_options("nls", cop_band_hz=[0.3, 1.0]).cop_band == (0.3, 1.0)


def test_an_unknown_keyword_names_the_closest_option():
    import pytest

    from pllsway.app.fitting import fit_options
    from pllsway.errors import PllswayInputError
    with pytest.raises(PllswayInputError, match="did you mean 'lock_surrogates'"):
        fit_options("paper", surrogates=10)
