"""The report's HTML pieces (app/report_html): text from input files is escaped, numbers
are shown as Table I shows them, the verdict and the intervals say what they are, and the
page holds its parts in order."""

import re
from types import SimpleNamespace

import pandas as pd

from pllsway.app.report_html import (
    SUBJECT_KEYS,
    escape,
    html_table,
    intervals_html,
    marked_values,
    page,
    trust_html,
    warnings_html,
)

HOSTILE = '<script>alert("x")</script>&'


def test_text_from_files_is_escaped():
    assert escape(HOSTILE) == "&lt;script&gt;alert(&quot;x&quot;)&lt;/script&gt;&amp;"
    table = html_table([{"subject": HOSTILE}], ("subject",))
    assert "<script>" not in table and "&lt;script&gt;" in table
    assert "<script>" not in warnings_html([HOSTILE])


def test_a_table_shows_floats_to_three_digits_and_undetermined_values():
    t = html_table([{"a": 0.123456, "b": None, "c": 7}], ("a", "b", "c"))
    cells = re.findall(r"<td[^>]*>(.*?)</td>", t)
    assert cells == ["0.123", "undetermined", "7"]  # "{:.3g}", None is undetermined
    assert re.findall(r"<th>(.*?)</th>", t) == ["a", "b", "c"]


def test_no_warnings_says_so_and_each_warning_is_an_item():
    assert "no warnings" in warnings_html([])
    assert warnings_html(["one", "two"]).count("<li") == 2


def test_marked_values_carry_the_marks_of_table_i():
    record = {"tau_d_s": 0.25, "f_q_hz": 0.6, "A_f": 8.0, "n_trials": 5, "n_locked": 4,
              "basis": {"tau_d_s": "design"}, "flagged": {"A_f": {"kind": "implausible"}}}
    v = marked_values(record)
    assert list(v) == list(SUBJECT_KEYS)
    assert v["tau_d_s"].startswith("0.25") and v["tau_d_s"] != "0.25"  # a design mark
    assert v["A_f"].startswith("8") and v["A_f"] != "8"  # a flag mark
    assert v["f_q_hz"] == "0.6"  # determined by the data, not flagged: no mark


def test_the_verdict_is_coloured_by_what_it_says():
    for verdict, css in (("adequate", "pass"), ("inadequate", "fail"), (None, "warn")):
        html = trust_html({"adequacy": {"verdict": verdict, "reason": "r"}})
        assert f'<p class="{css}">adequacy:' in html


def test_intervals_give_level_replicates_and_each_bound():
    record = {"tau_d_s": 0.25, "ci": {"level": 0.95, "replicates": 200, "method": "bc",
                                      "tau_d_s": {"lower": 0.2, "upper": 0.31}}}
    html = intervals_html(record)
    assert "95% bootstrap intervals (200 replicates, bc)" in html
    assert re.findall(r"<td[^>]*>(.*?)</td>", html)[:4] == ["tau_d_s", "0.25", "0.2", "0.31"]
    assert intervals_html({"tau_d_s": 0.25}) == ""  # no intervals asked for


def test_the_page_holds_its_parts_in_order():
    fit = SimpleNamespace(run={"status": "finished"}, subjects={}, failures=[],
                          trials=pd.DataFrame())
    doc = "".join(page(fit, table_rows=[], cohort_figures="<p>FIGS</p>",
                       sections=["<p>S1</p>", "<p>S2</p>"], formats=("png",)))
    order = [doc.index(x) for x in ("<h2>Provenance", "<h2>Table I", "FIGS",
                                    "<h2>Subjects (2)", "<p>S1</p>", "<p>S2</p>")]
    assert order == sorted(order)
    assert doc.startswith("<!DOCTYPE html>") and doc.endswith("</body></html>")
    assert "figures/ (PNG)" in doc  # where the full-quality figures are
