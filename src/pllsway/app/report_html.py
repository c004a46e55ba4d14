"""The report's HTML: the page, its tables and its notes, from a fit's records.

Nothing here draws: the figures arrive as HTML (`pllsway.app.report` draws them and embeds
them). Every piece of text that comes from input files (subject ids, warnings, metadata)
is escaped (`escape`).
"""

from __future__ import annotations

import html

import numpy as np

from .._phase import circular_mean_deg, circular_std_deg
from .._version import __version__
from ..fit.bootstrap import interval_remarks
from ..io.fit_folder import FIGURES_DIR, FIGURES_PDF
from ..parameters import PARAMETERS
from ..study.inclusion import usable_records
from ..study.stats import observation_tests
from ..study.table import (
    UNDETERMINED,
    format_value,
    marks,
    table_cells,
    table_footnotes,
    warning_counts,
    warning_summary,
)

__all__ = ["escape", "html_table", "SUBJECT_KEYS", "marked_values", "trust_html",
           "intervals_html", "warnings_html", "page"]

_STYLE = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px;
text-align:right}th{background:#eee}img{max-width:100%;border:1px solid #ddd;margin:4px 0}
.warn{color:#a40}.pass{color:#070}.fail{color:#a00}section{margin-top:2em}
.note{font-size:12px;color:#555;margin:2px 0}td.t{text-align:left}
figure{display:inline-block;width:48%;margin:0.5%;vertical-align:top}
figure.wide{width:98%}figcaption{font-size:12px;color:#555}
details{border-top:1px solid #ccc;padding:4px 0}
summary{cursor:pointer;font-weight:bold}"""

# After loading, the page records whether every figure decoded (a check for tests and for
# anyone who opens the page with the developer tools): body[data-figures] = "N ok" or the
# number that failed.
_SELF_CHECK = ("<script>window.addEventListener('load',function(){var im=document.images,"
               "bad=0;for(var i=0;i<im.length;i++){if(!im[i].naturalWidth){bad++;}}"
               "document.body.setAttribute('data-figures',bad?('broken '+bad):(im.length+' ok'"
               "));});</script>")


def escape(v) -> str:
    return html.escape(str(v))


def html_table(rows: list, columns) -> str:
    head = "".join(f"<th>{escape(c)}</th>" for c in columns)
    body = []
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c, "")
            text = format_value(v, "{:.3g}") if v is None or isinstance(v, float) else str(v)
            left = ' class="t"' if len(text) > 12 else ""
            cells.append(f"<td{left}>{escape(text)}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


def _table_i(rows: list) -> str:
    """Table I with its marks (design, flagged), each subject's adequacy and the footnotes."""
    head, body = table_cells(rows, short=False)
    th = "".join(f"<th>{escape(h)}</th>" for h in head)
    tr = []
    for cells in body:
        css = {"adequate": ' class="pass"', "inadequate": ' class="fail"',
               "indistinguishable": ' class="warn"'}.get(cells[-1], "")
        tds = "".join(f"<td>{escape(c)}</td>" for c in cells[:-1])
        tr.append(f"<tr>{tds}<td{css}>{escape(cells[-1])}</td></tr>")
    notes = "".join(f"<p class='note'>{escape(n)}</p>"
                    for n in table_footnotes(rows, short=False))
    return f"<table><tr>{th}</tr>{''.join(tr)}</table>{notes}"


#: A subject's summary row: Table I's model parameters, the trial counts, Table I's measures.
SUBJECT_KEYS = (tuple(p.key for p in PARAMETERS if p.in_table and p.kind == "model")
                + ("n_trials", "n_locked")
                + tuple(p.key for p in PARAMETERS if p.in_table and p.kind != "model"))


def marked_values(record: dict) -> dict:
    """A subject's values as text, with the marks of Table I on design and flagged ones."""
    design = [k for k, b in (record.get("basis") or {}).items() if b == "design"]
    flagged = record.get("flagged") or {}
    out = {}
    for k in SUBJECT_KEYS:
        v = record.get(k)
        out[k] = format_value(v, "{:.3g}") + (marks(k, design, flagged)
                                              if isinstance(v, float) else "")
    return out


def trust_html(record: dict) -> str:
    """A subject's adequacy verdict and what determined each parameter (provenance)."""
    a = record.get("adequacy") or {}
    verdict = a.get("verdict") or UNDETERMINED
    css = {"adequate": "pass", "inadequate": "fail"}.get(verdict, "warn")
    nums = ", ".join(f"{k} {a[k]:.3g}" for k in ("p_chance", "p_pll", "p_linear")
                     if isinstance(a.get(k), (int, float)))
    out = [f'<p class="{css}">adequacy: {escape(verdict)} '
           f'({escape(a.get("reason", ""))}{"; " + nums if nums else ""})</p>']
    advice = (record.get("design_precision") or {}).get("advice")
    if advice:  # what the protocol run could determine, and what would determine more
        out.append(f'<p class="warn">protocol: {escape(advice)}</p>')
    if record.get("platform_unit") == "deg":
        out.append(f'<p class="warn">phase reference: {escape(record.get("phase_reference"))}'
                   f'</p>')
    basis, reasons = record.get("basis") or {}, record.get("basis_reason") or {}
    flagged = record.get("flagged") or {}
    rows = [{"parameter": k, "determined by": v or UNDETERMINED, "why": reasons.get(k, ""),
             "flag": (flagged.get(k) or {}).get("kind", "")} for k, v in basis.items()]
    return "".join(out) + html_table(rows, ("parameter", "determined by", "why", "flag"))


def intervals_html(record: dict) -> str:
    """The bootstrap intervals, each with its estimate and, where it needs one, a remark."""
    ci = record.get("ci")
    if not ci:
        return ""
    remarks = interval_remarks(record)
    rows = []
    for k, v in ci.items():
        if isinstance(v, dict) and "lower" in v:
            rows.append({"quantity": k, "estimate": record.get(k, ""), "lower": v["lower"],
                         "upper": v["upper"], "remark": remarks.get(k, "")})
    flagged = sum(bool(r["remark"]) for r in rows)
    level = ci.get("level")
    level = f"{level:.0%}" if isinstance(level, (int, float)) else "?"
    return (f"<p>{escape(level)} bootstrap intervals ({escape(ci.get('replicates', '?'))} "
            f"replicates, {escape(ci.get('method', 'percentile'))}){'; ' if flagged else ''}"
            f"{'<span class=warn>' + str(flagged) + ' flagged</span>' if flagged else ''}:"
            f"</p>" + html_table(rows, ("quantity", "estimate", "lower", "upper", "remark")))


def warnings_html(lines, none="no warnings") -> str:
    if not lines:
        return f"<p class='note'>{none}</p>"
    return "<ul>" + "".join(f'<li class="warn">{escape(w)}</li>' for w in lines) + "</ul>"


def _observations(fit) -> str:
    """The paper's observations C and D tested on the cohort's locked trials."""
    from .trial_table import locked_mask, platform_amplitude

    df = fit.trials
    if not len(df):
        return ""
    df = df[locked_mask(df)]
    amp = platform_amplitude(df)  # each trial in its own unit (mm or deg)
    rows = [{"subject": r["subject"], "f_platform_hz": r["f_platform_hz"],
             "A_platform": a, "theta_deg": r["theta_deg"], "locked": True}
            for (_, r), a in zip(df.iterrows(), amp)]
    # tau_d and F_q where the rule of pllsway.study.inclusion lets a cohort analysis use them
    usable = usable_records({sid: sf.record for sid, sf in fit.subjects.items()},
                            ("tau_d_s", "f_q_hz"))
    out = observation_tests(rows, usable)
    left = sorted(sid for sid, r in usable.items() if None in r.values())
    c, d = out["C"], out["D"]

    def line(name, text, p):
        css = "warn" if p is None else ("pass" if p < 0.05 else "fail")
        shown = "not testable" if p is None else f"p = {p:.3g}"
        return f'<li class="{css}">{name}: {escape(text)} ({shown})</li>'

    return ("<h3>Observations C and D on the cohort's locked trials</h3><ul>"
            + line("C", f"the residual phase has the sign of F_q - f in {c['agree']} of "
                        f"{c['n']} trials (one-sided binomial test)", c["p"])
            + line("D", f"its magnitude against the platform amplitude within "
                        f"{d['groups']} frequency group(s), {d['n']} trials: Kendall tau "
                        + format_value(d["tau"], "{:.2f}") + " (one-sided, Stouffer)", d["p"])
            + "</ul><p class='note'>With the paper's method tau_d is fitted to the same "
              "phases, so C is lenient (docs/trust.md)."
            + (f" Trials of {len(left)} subject(s) left out, their tau_d or F_q undetermined "
               f"or flagged ({escape(', '.join(left))})." if left else "") + "</p>")


def _phase_stats(fit) -> str:
    """Circular mean and spread of the locked trials' phase shifts per platform frequency,
    per condition and group where the cohort has more than one (a mean over two conditions
    is a number of neither)."""
    from .trial_table import frequency_groups, locked_mask

    df = fit.trials
    if not len(df):
        return "<p class='note'>no trials</p>"
    locked = df[locked_mask(df)]
    who = [k for k in ("condition", "group") if k in locked.columns
           and len({v for v in locked[k] if isinstance(v, str) and v}) > 1]
    rows = []
    groups = frequency_groups(locked["f_platform_hz"])
    levels = (sorted({tuple(r) for r in locked[who].astype(str).to_numpy()}) if who
              else [()])
    for level in levels:
        mine = np.ones(len(locked), bool)
        for k, v in zip(who, level):
            mine &= locked[k].astype(str).to_numpy() == v
        for g in sorted(set(groups[np.isfinite(groups) & mine])):
            th = locked["theta_deg"].to_numpy(float)[(groups == g) & mine]
            rows.append({**dict(zip(who, level)), "f_platform_hz": f"{g:.3g}",
                         "n": str(len(th)),  # deg to 0.1
                         "circular_mean_deg": f"{circular_mean_deg(th):.1f}",
                         # one trial has no spread to speak of: not 0.0
                         "circular_std_deg": (f"{abs(circular_std_deg(th)):.1f}"
                                              if len(th) > 1 else "undefined (1 trial)")})
    if not rows:
        return "<p class='note'>no locked trial</p>"
    return html_table(rows, (*who, "f_platform_hz", "n", "circular_mean_deg",
                             "circular_std_deg"))


def _provenance(fit) -> str:
    """What ran: the run marker's command, cohort, times, status and options."""
    run = fit.run or {}
    methods = sorted({sf.method for sf in fit.subjects.values()})
    items = [("pllsway", __version__), ("method", ", ".join(methods) or UNDETERMINED),
             ("command", run.get("command")), ("cohort", run.get("cohort")),
             ("started (UTC)", run.get("started_utc")),
             ("finished (UTC)", run.get("finished_utc")), ("status", run.get("status")),
             ("subjects fitted", len(fit.subjects)), ("subjects failed", len(fit.failures))]
    rows = "".join(f"<tr><th>{escape(k)}</th><td class='t'>{escape(format_value(v))}</td></tr>"
                   for k, v in items if v is not None)
    status = run.get("status")
    warn = ("" if status in (None, "finished") else
            f"<p class='fail'>the run marker says '{escape(status)}': the fit did not finish; "
            f"these results may be incomplete</p>")
    return f"<table>{rows}</table>{warn}"


def _cohort_warnings(fit) -> str:
    counts = {sid: warning_counts(sf.record) for sid, sf in fit.subjects.items()}
    lines = warning_summary(counts, where="each subject's section below")
    out = [warnings_html(lines, "no subject has a warning")]
    if fit.failures:
        out.append(f"<p class='fail'>{len(fit.failures)} subject(s) could not be fitted "
                   f"(errors.csv):</p>"
                   + html_table(fit.failures, ("subject", "kind", "error")))
    return "".join(out)


def _files_note(formats) -> str:
    """Where the figures are at full quality (the report's formats)."""
    names = [f.upper() for f in formats if f != "pdf"]
    where = ([f"{FIGURES_DIR}/ ({', '.join(names)})"] if names else []) + (
        [f"{FIGURES_DIR}/{FIGURES_PDF}"] if "pdf" in formats else [])
    if not where:
        return "Figure files were not asked for (pllsway report --formats)."
    return f"Figures at full quality: {' and '.join(where)}."


def page(fit, *, table_rows: list, cohort_figures: str, sections: list, formats) -> list:
    """The report's HTML, as lines: the conventions, the provenance, the warnings, Table I
    (`table_rows`: table.csv's rows), the phase statistics, the cohort's figures (their
    HTML, drawn by `pllsway.app.report`), the observations and each subject's section."""
    doc = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>pllsway report</title>"
           f"<style>{_STYLE}</style></head><body>",
           "<h1>PLL model of sway: cohort report</h1>",
           "<p>Conventions: theta = psi_cop - phi_platform - 90 deg (negative: the CoP lags), "
           "A_f in rad/s per platform unit; Schilling &amp; Robinson, IEEE TNSRE 18(3), "
           f"2010. Undetermined values read 'undetermined'. {_files_note(formats)}"
           "</p>",
           "<h2>Provenance</h2>", _provenance(fit),
           "<h2>Warnings</h2>", _cohort_warnings(fit),
           "<h2>Table I</h2>", _table_i(table_rows),
           "<h2>Phase shifts by frequency (circular statistics)</h2>", _phase_stats(fit),
           "<h2>Cohort figures</h2>", cohort_figures, _observations(fit),
           f"<h2>Subjects ({len(sections)})</h2>", *sections, _SELF_CHECK, "</body></html>"]
    return doc
