"""The paper's Table I: one row per subject, then the cohort's mean, standard deviation and n.

A subject's row is read off its model.json contents (`table_row`), so a row rebuilt from
the file of an earlier run (``fit --resume``) is the row of the fit that wrote it. The
columns derive from `pllsway.parameters`, then three marks per subject:

* ``design_determined``: the keys whose basis is "design" (they follow from the stimulus
  frequencies and amplitudes alone, `pllsway.fit.provenance`), separated by spaces;
* ``adequate``: "yes", "no" or "" (undetermined), from the adequacy verdict
  (`pllsway.fit.adequacy`);
* ``flagged``: the keys whose value is outside its plausible range, on a bound, or of a
  subject whose model is not adequate (`pllsway.fit.plausibility`).

Flagged values are left out of the mean and std rows; the ``n`` row says how many subjects
each column's mean averages.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..errors import PllswayInputError
from ..fit.data import IDENTITY_KEYS, identity_of
from ..parameters import parameter, table_interval_keys, table_keys

__all__ = ["TABLE_COLUMNS", "MARK_COLUMNS", "SUMMARY_ROWS", "check_table_subjects", "table_row",
           "table_with_summary", "table_columns", "cohort_table", "format_table",
           "DESIGN_MARK", "FLAG_MARK", "table_footnotes", "table_cells", "marks",
           "warning_counts", "warning_summary", "UNDETERMINED", "UNDETERMINED_CELL",
           "VERDICT_CELLS", "format_value", "with_verdicts"]

#: How an undetermined value (null in model.json, an empty cell in CSV) reads wherever
#: pllsway shows it to a person: tables, summaries and the report.
UNDETERMINED = "undetermined"

#: How an undetermined value reads in a cell of the printed Table I (with a footnote).
UNDETERMINED_CELL = "-"

#: The printed Table I's ``adequate`` cell of each adequacy verdict (`pllsway.fit.adequacy`).
VERDICT_CELLS = {"adequate": "yes", "inadequate": "no", "indistinguishable": "~",
                 "undetermined": UNDETERMINED_CELL}


def format_value(v, fmt: str = "{:.4g}") -> str:
    """A value as text: numbers by `fmt`, None and NaN as `UNDETERMINED`, lists in brackets.

    Examples
    --------
    >>> format_value(0.123456), format_value(None), format_value(float("nan"))
    ('0.1235', 'undetermined', 'undetermined')
    """
    if v is None or (isinstance(v, float) and v != v):
        return UNDETERMINED
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(format_value(x, fmt) for x in v) + "]"
    if isinstance(v, bool) or not isinstance(v, (int, float, np.floating, np.integer)):
        return str(v)
    return fmt.format(v)

#: Marks of a value that follows from the design, and of a flagged value.
DESIGN_MARK, FLAG_MARK = "\u2020", "*"

#: Value columns of table.csv (docs/conventions.md), the paper's Table I.
TABLE_COLUMNS = ("subject",) + table_keys()

#: The marks of each subject's row, after the values, and who the subject is.
MARK_COLUMNS = ("design_determined", "adequate", "flagged", *IDENTITY_KEYS)

#: Labels of the summary rows after the subjects.
SUMMARY_ROWS = ("mean", "std", "n")

_ADEQUATE = {"adequate": "yes", "inadequate": "no"}


def check_table_subjects(names) -> None:
    """Refuse subjects whose row of Table I would read as one of its summary rows."""
    bad = sorted(set(map(str, names)) & set(SUMMARY_ROWS))
    if bad:
        raise PllswayInputError(f"subject(s) {', '.join(bad)}: these names are Table I's "
                                f"summary rows ({', '.join(SUMMARY_ROWS)}); rename the subject")


def table_row(d: dict) -> dict:
    """A subject's Table I row from its model.json contents (None becomes NaN).

    Interval columns ``KEY_lo``, ``KEY_hi`` are added when the fit has intervals.

    Examples
    --------
    >>> row = table_row({"subject": "S1", "tau_d_s": 0.25, "f_q_hz": None})
    >>> row["tau_d_s"], row["f_q_hz"]
    (0.25, nan)
    """
    nan = float("nan")

    def val(key):
        v = d.get(key)
        return nan if v is None else float(v)

    row = {"subject": d["subject"], **{k: val(k) for k in table_keys()}}
    basis = d.get("basis") or {}
    row["design_determined"] = " ".join(k for k in table_keys() if basis.get(k) == "design")
    verdict = (d.get("adequacy") or {}).get("verdict")
    row["adequate"] = _ADEQUATE.get(str(verdict), "")
    row["adequacy"] = verdict  # the printed table's mark; table.csv keeps yes / no / empty
    row["flagged"] = " ".join(k for k in table_keys() if k in (d.get("flagged") or {}))
    row.update(identity_of(d["subject"], d, text=True))
    ci = d.get("ci")
    if ci:
        for key in table_interval_keys():
            iv = ci.get(key)
            row[f"{key}_lo"] = nan if not iv else float(iv["lower"])
            row[f"{key}_hi"] = nan if not iv else float(iv["upper"])
    return row


def table_columns(rows) -> tuple:
    """table.csv columns: Table I's, then interval columns when any row has them."""
    extra = [f"{k}_{e}" for k in table_interval_keys() for e in ("lo", "hi")
             if any(f"{k}_{e}" in r for r in rows)]
    return TABLE_COLUMNS + MARK_COLUMNS + tuple(extra)


def summary_levels(rows) -> list:
    """The (condition, group) levels that Table I's summary rows average within: one
    empty level when the subjects share one, else each level found (sorted)."""
    keys = sorted({(r.get("condition") or "", r.get("group") or "") for r in rows})
    return [("", "")] if len(keys) <= 1 else keys


def _summary(rows: list, level: tuple) -> list:
    """The mean, std and n rows of `rows` (see `table_with_summary`)."""
    mean: dict[str, Any] = {"subject": SUMMARY_ROWS[0]}
    std: dict[str, Any] = {"subject": SUMMARY_ROWS[1]}
    count: dict[str, Any] = {"subject": SUMMARY_ROWS[2]}
    for col in table_keys():
        vals = np.array([r.get(col, np.nan) if col not in r.get("flagged", "").split()
                         else np.nan for r in rows], dtype=float)
        vals = vals[np.isfinite(vals)]
        mean[col] = float(vals.mean()) if vals.size else float("nan")
        std[col] = float(vals.std(ddof=1)) if vals.size > 1 else float("nan")
        count[col] = int(vals.size)
    design = " ".join(k for k in table_keys()
                      if any(k in r.get("design_determined", "").split() for r in rows))
    for summary in (mean, std, count):
        summary.update(design_determined=design, adequate="", flagged="", participant="",
                       condition=level[0], group=level[1])
    return [mean, std, count]


def table_with_summary(rows: list[dict]) -> list[dict]:
    """Table I: one row per subject, then a mean, a standard-deviation and an ``n`` row.

    The mean and the (sample, ddof = 1, as the paper's sigma row) standard deviation of
    each column are taken over the subjects for which the value is determined and not
    flagged; ``n`` counts them. Where the subjects come from more than one condition or
    group, the three rows are given for each (condition, group) level, which their
    ``condition`` and ``group`` columns name (a mean over two conditions is a number of
    neither), and the subjects are listed level by level. Intervals are per subject: they
    get no mean or std. The summary rows' ``design_determined`` lists the columns that
    average design values.

    Examples
    --------
    >>> rows = [{"subject": "a", "tau_d_s": 0.2}, {"subject": "b", "tau_d_s": 0.3},
    ...         {"subject": "c", "tau_d_s": 2.0, "flagged": "tau_d_s"}]
    >>> summary = table_with_summary(rows)[-3:]
    >>> round(summary[0]["tau_d_s"], 3), summary[2]["tau_d_s"]
    (0.25, 2)
    """
    rows = list(rows)
    levels = summary_levels(rows)
    out = list(rows) if len(levels) == 1 else sorted(  # subjects grouped by level
        rows, key=lambda r: ((r.get("condition") or ""), (r.get("group") or "")))
    for level in levels:
        within = rows if len(levels) == 1 else [
            r for r in rows if ((r.get("condition") or ""), (r.get("group") or "")) == level]
        out += _summary(within, level)
    return out


def cohort_table(fits) -> list[dict]:
    """Table I from fitted subjects (`pllsway.fit.subject.SubjectEstimate`), with summaries."""
    return table_with_summary([table_row(f.to_dict()) for f in fits])


def table_footnotes(rows, *, short: bool = True) -> list:
    """The footnotes that the marks used in `rows` need, one line each (`short`: those of
    the short cells of `table_cells` too)."""
    subjects = [r for r in rows if r["subject"] not in SUMMARY_ROWS]
    notes = []
    if any(r.get("design_determined") for r in rows):
        notes.append(f"{DESIGN_MARK} follows from the stimulus design (the trials' frequencies "
                     f"and amplitudes) alone, not from the subject (docs/trust.md)")
    if any(r.get("flagged") for r in rows):
        notes.append(f"{FLAG_MARK} flagged: on a bound of the fit, trading off with another "
                     f"parameter on this design, outside its plausible range, of a model that "
                     f"is inadequate or undetermined, or (E_theta, E_a) the error of a fit "
                     f"with no residual degree of freedom or above its interval; left out of "
                     f"mean and std (model.json: flagged)")
    if short and any(_undetermined(r.get(k)) for r in rows for k in table_keys()):
        notes.append(f"{UNDETERMINED_CELL} undetermined: the data do not determine it "
                     f"(model.json: null, and its basis_reason says why)")
    notes.append("A_f in rad/s per unit of platform motion (mm, or deg for a tilt: "
                 "model.json's A_f_unit)")
    if subjects and short:
        notes.append("adequate (docs/trust.md): yes = the phases fit the PLL better than chance "
                     "and better than a linear system (delay plus constant phase); ~ = better "
                     "than chance, but on this design no better than the linear system "
                     "(values kept); no = inadequate (values flagged); - = not judged (no model, "
                     "or no more locked trials than its phase parameters; values flagged). It "
                     "tests the phases' shape, not that the values are right")
    elif subjects:
        notes.append("adequacy (docs/trust.md): adequate = the phases fit the PLL better than "
                     "chance and better than a linear system (delay plus constant phase); "
                     "indistinguishable = better than chance, but on this design no better "
                     "than the linear system (values kept); inadequate (values flagged); "
                     "undetermined = not judged (no model, or no more locked trials than its "
                     "phase parameters; values flagged). It tests the phases' shape, not that "
                     "the values are right")
    return notes


def _undetermined(v) -> bool:
    return v is None or (isinstance(v, float) and not np.isfinite(v))


def marks(key: str, design_keys, flagged_keys) -> str:
    """The marks a value of `key` carries: `DESIGN_MARK`, then `FLAG_MARK`, as they apply."""
    return ((DESIGN_MARK if key in design_keys else "")
            + (FLAG_MARK if key in flagged_keys else ""))


def _cell(r, col, fmt, undetermined=UNDETERMINED_CELL):
    v = r.get(col)
    if v is None or not np.isfinite(v):
        return undetermined
    if r["subject"] == "n":
        return f"{int(v)}"
    cell = fmt.format(v)
    lo, hi = r.get(f"{col}_lo"), r.get(f"{col}_hi")
    if lo is not None and np.isfinite(lo) and np.isfinite(hi):
        cell += f" [{fmt.format(lo)}, {fmt.format(hi)}]"
    return cell + marks(col, r.get("design_determined", "").split(),
                        r.get("flagged", "").split())


def table_cells(rows, *, short: bool = True) -> tuple[list, list]:
    """Table I as text cells: the header, then one list of cells per row (the paper's
    columns and precision, `pllsway.parameters`; the marks; each subject's adequacy).
    `short`: undetermined values as `UNDETERMINED_CELL` and the verdicts as
    `VERDICT_CELLS` (a table printed in a terminal, with `table_footnotes`); else in
    words (a table with room, the report's)."""
    params = [parameter(col) for col in TABLE_COLUMNS[1:]]
    who = [k for k in ("condition", "group") if any(r.get(k) for r in rows)]
    head = (["subject"] + who + [p.header for p in params]
            + ["adequacy" if not short else "adequate"])
    missing = UNDETERMINED_CELL if short else UNDETERMINED
    body = [[str(r["subject"])] + [str(r.get(k) or "") for k in who]
            + [_cell(r, p.key, p.fmt, missing) for p in params]
            + [("" if r["subject"] in SUMMARY_ROWS else
                _adequate_cell(r) if short else _verdict_word(r))]
            for r in rows]
    return head, body


def _verdict_word(r) -> str:
    """The row's verdict in words (from table.csv alone: adequate, inadequate, or
    "indistinguishable or undetermined", which the file does not tell apart)."""
    verdict = r.get("adequacy")
    if verdict:
        return str(verdict)
    return {"yes": "adequate", "no": "inadequate"}.get(
        r.get("adequate") or "", "indistinguishable or undetermined")


def with_verdicts(rows, records: dict) -> list:
    """`rows` read from table.csv (whose ``adequate`` is only yes / no / empty), each with
    its subject's adequacy verdict from `records` (model.json contents by subject)."""
    return [{**r, "adequacy": (records[r["subject"]].get("adequacy") or {}).get("verdict")}
            if r["subject"] in records else r for r in rows]


def _adequate_cell(r) -> str:
    """`VERDICT_CELLS` of the row's verdict (a row read from table.csv has only yes / no /
    empty: empty is then "~ or -", which the file does not tell apart)."""
    verdict = r.get("adequacy")
    if verdict in VERDICT_CELLS:
        return VERDICT_CELLS[verdict]
    return {"yes": "yes", "no": "no"}.get(r.get("adequate") or "", UNDETERMINED_CELL)


def format_table(rows) -> str:
    """Table I as aligned text: `table_cells` in columns, then the marks' footnotes.

    Parameters
    ----------
    rows : list of dict
        `table_with_summary` rows.
    """
    head, body = table_cells(rows)
    widths = [max(len(x) for x in col) for col in zip(head, *body)]
    line = lambda cells: "  ".join(c.rjust(w) for c, w in zip(cells, widths))  # noqa: E731
    out = [line(head), line(["-" * w for w in widths])]
    n_subjects = sum(r["subject"] not in SUMMARY_ROWS for r in rows)
    for i, cells in enumerate(body):
        if i == n_subjects and n_subjects < len(body):
            out.append(line(["-" * w for w in widths]))
        out.append(line(cells))
    return "\n".join(out + table_footnotes(rows))


def warning_counts(d: dict) -> dict:
    """What a subject's model.json warns about: ``{"warnings", "verdict", "flags": {kind: n}}``."""
    kinds: dict = {}
    for f in (d.get("flagged") or {}).values():
        kinds[f["kind"]] = kinds.get(f["kind"], 0) + 1
    design = (d.get("design_precision") or {}).get("parameters") or {}
    lost = [k for k in ("tau_d_s", "f_q_hz", "A_f")
            if k in design and not design[k].get("determined")]
    return {"warnings": len(d.get("warnings") or []),
            "verdict": (d.get("adequacy") or {}).get("verdict"), "flags": kinds,
            "design_lost": lost,
            "design_advice": (d.get("design_precision") or {}).get("advice")}


def warning_summary(counts: dict, where: str = "model.json") -> list:
    """A few lines on a cohort's warnings from `warning_counts` by subject (none: []), and
    one on what the protocol run could determine (model.json's ``design_precision``)."""
    return _warning_lines(counts, where) + _design_lines(counts)


def _design_lines(counts: dict) -> list:
    lost = {s: c for s, c in counts.items() if c.get("design_lost")}
    if not lost:
        return []
    first = next(iter(lost))
    names = {"tau_d_s": "tau_d", "f_q_hz": "F_q", "A_f": "A_f"}
    which = ", ".join(names[k] for k in lost[first]["design_lost"])
    return [f"protocol: the trials run cannot determine {which} for {len(lost)} of {len(counts)} "
            f"subject(s) (design_precision in model.json); {first}: "
            f"{lost[first]['design_advice']}"]


def _warning_lines(counts: dict, where: str) -> list:
    warned = [s for s, c in counts.items() if c["warnings"]]
    if not warned:
        return []
    verdicts: dict = {}
    kinds: dict = {}
    for c in counts.values():
        verdicts[c["verdict"]] = verdicts.get(c["verdict"], 0) + 1
        for k, n in c["flags"].items():
            kinds[k] = kinds.get(k, 0) + n
    words = {"bound": "on a bound", "tradeoff": "trading off on the design",
             "range": "outside the plausible range",
             "adequacy": "of a model inadequate or undetermined",
             "dof": "errors of a fit with no residual degree of freedom",
             "interval": "errors above their interval"}
    lines = [f"warnings: {len(warned)} of {len(counts)} subject(s) have warnings; adequacy: "
             + ", ".join(f"{n} {v or 'not assessed'}" for v, n in sorted(
                 verdicts.items(), key=lambda kv: str(kv[0])))]
    if kinds:
        lines.append("flagged values (left out of mean and std): " + ", ".join(
            f"{n} {words.get(k, k)}" for k, n in sorted(kinds.items())))
    lines.append(f"read them in {where} (warnings, flagged, adequacy)")
    return lines

