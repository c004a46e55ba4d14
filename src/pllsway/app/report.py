"""`pllsway report DIR`: one self-contained report.html for a fitted cohort.

Everything is embedded (figures as base64 PNG, styles inline): the file opens offline and can
be shared alone. Every piece of text that comes from input files (subject ids, warnings,
metadata) is HTML-escaped.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd

from .._phase import circular_mean_deg, circular_std_deg
from .._version import __version__
from ..errors import PllswayInputError
from ..io.atomic import atomic_write_bytes, atomic_write_text
from ..io.cohort_folder import read_subject
from ..io.fit_files import read_table
from ..io.outputs import RUN_MARKER
from ..model.capture import capture_grid, capture_map, check_claims
from ..model.dual import dual_frequency_response
from ..model.pll import PLLModel
from ..parameters import PARAMETERS
from ..signal.sinusoids import DEFAULT_PLATFORM_BAND_HZ, extract_sinusoid
from ..study.stats import observation_tests
from ..study.table import marks, table_cells, table_footnotes

__all__ = ["build_report", "FIGURE_FILES"]

#: Figure files written to figures/ beside report.html (PNG and SVG), by paper figure; per
#: subject also SUBJECT_fig01_extraction, _fig03_frequency, _fig05_phase, _fig06_amplitude.
FIGURE_FILES = {
    "fig03_common_frequencies": "Fig. 3: smoothed PLL frequency at 0.5 and 0.75 Hz",
    "fig07_phase_vs_lambda": "Fig. 7: phase shift against normalised frequency",
    "fig08_gain": "Fig. 8: amplitude gain against frequency",
    "fig09_residual_phase": "Fig. 9: residual phase against amplitude",
    "fig10_dual_frequency": "Fig. 10: single and dual-frequency PSD",
    "capture_map": "Capture-range map of the first subject's model",
}

_STYLE = """body{font-family:sans-serif;max-width:1100px;margin:2em auto;color:#222}
table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px;
text-align:right}th{background:#eee}img{max-width:100%;border:1px solid #ddd;margin:4px 0}
.warn{color:#a40}.pass{color:#070}.fail{color:#a00}section{margin-top:2em}
.note{font-size:12px;color:#555;margin:2px 0}td.t{text-align:left}
figure{display:inline-block;width:48%;margin:0.5%;vertical-align:top}
figcaption{font-size:12px;color:#555}"""


# After loading, the page records whether every figure decoded (a check for tests and for
# anyone who opens the page with the developer tools): body[data-figures] = "N ok" or the
# number that failed.
_SELF_CHECK = ("<script>window.addEventListener('load',function(){var im=document.images,"
               "bad=0;for(var i=0;i<im.length;i++){if(!im[i].naturalWidth){bad++;}}"
               "document.body.setAttribute('data-figures',bad?('broken '+bad):(im.length+' ok'"
               "));});</script>")


def _png(fig, stem: Path | None = None) -> str:
    """The figure as base64 PNG; with `stem`, also written as stem.png and stem.svg."""
    import matplotlib.pyplot as plt

    from .plotting import figure_bytes

    png = figure_bytes(fig, "png")
    if stem is not None:
        atomic_write_bytes(stem.with_suffix(".png"), png)
        atomic_write_bytes(stem.with_suffix(".svg"), figure_bytes(fig, "svg"))
    plt.close(fig)
    return base64.b64encode(png).decode("ascii")


def _figure(b64: str, caption: str) -> str:
    return (f'<figure><img alt="{html.escape(caption)}" src="data:image/png;base64,{b64}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def _table_i(rows: list) -> str:
    """Table I with its marks (design, flagged), each subject's adequacy and the footnotes."""
    head, body = table_cells(rows)
    th = "".join(f"<th>{html.escape(h)}</th>" for h in head)
    tr = []
    for cells in body:
        css = {"yes": ' class="pass"', "no": ' class="fail"'}.get(cells[-1], "")
        tds = "".join(f"<td>{html.escape(c)}</td>" for c in cells[:-1])
        tr.append(f"<tr>{tds}<td{css}>{html.escape(cells[-1])}</td></tr>")
    notes = "".join(f"<p class='note'>{html.escape(n)}</p>" for n in table_footnotes(rows))
    return f"<table><tr>{th}</tr>{''.join(tr)}</table>{notes}"


def _marked(model_d: dict, keys) -> dict:
    """A subject's values, with the marks of Table I on design and flagged ones."""
    design = [k for k, b in (model_d.get("basis") or {}).items() if b == "design"]
    flagged = model_d.get("flagged") or {}
    out = {}
    for k in keys:
        v = model_d.get(k)
        if isinstance(v, float) and np.isfinite(v):
            v = f"{v:.3g}" + marks(k, design, flagged)
        out[k] = v
    return out


def _trust(model_d: dict) -> str:
    """A subject's adequacy verdict and what determined each parameter."""
    a = model_d.get("adequacy") or {}
    verdict = a.get("verdict", "undetermined")
    css = {"adequate": "pass", "inadequate": "fail"}.get(verdict, "warn")
    nums = ", ".join(f"{k} {a[k]:.3g}" for k in ("p_chance", "aicc_pll", "aicc_linear")
                     if isinstance(a.get(k), (int, float)))
    out = [f'<p class="{css}">adequacy: {html.escape(verdict)} '
           f'({html.escape(a.get("reason", ""))}{"; " + nums if nums else ""})</p>']
    if model_d.get("platform_unit") == "deg":
        out.append(f'<p class="warn">phase reference: '
                   f'{html.escape(str(model_d.get("phase_reference", "")))}</p>')
    basis, reasons = model_d.get("basis") or {}, model_d.get("basis_reason") or {}
    flagged = model_d.get("flagged") or {}
    rows = [{"parameter": k, "basis": v if v is not None else "undetermined",
             "why": reasons.get(k, ""), "flag": flagged.get(k, {}).get("kind", "")}
            for k, v in basis.items()]
    return "".join(out) + _table(rows, ("parameter", "basis", "why", "flag"))


def _table(rows: list, columns) -> str:
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in columns)
    body = []
    for r in rows:
        cells = []
        for c in columns:
            v = r.get(c, "")
            if isinstance(v, float):
                v = "-" if not np.isfinite(v) else f"{v:.3g}"
            left = ' class="t"' if isinstance(v, str) and len(v) > 12 else ""
            cells.append(f"<td{left}>{html.escape(str(v))}</td>")
        body.append("<tr>" + "".join(cells) + "</tr>")
    return f"<table><tr>{head}</tr>{''.join(body)}</table>"


#: A subject's summary row: Table I's model parameters, the trial counts, Table I's measures.
_SUBJECT_KEYS = (tuple(p.key for p in PARAMETERS if p.in_table and p.kind == "model")
                 + ("n_trials", "n_locked")
                 + tuple(p.key for p in PARAMETERS if p.in_table and p.kind != "model"))

#: Platform frequencies of the paper's cohort Fig. 3, Hz, and the match tolerance.
_COMMON_HZ = (0.5, 0.75)
_COMMON_TOL_HZ = 0.01


def _subject_section(sub_dir: Path, cohort: Path | None, figdir: Path,
                     common: dict) -> tuple[str, list]:
    """One subject's HTML; adds its model's F(t) at the common frequencies to `common`."""
    from . import plotting

    model_d = json.loads((sub_dir / "model.json").read_text(encoding="utf-8"))
    trials = pd.read_csv(sub_dir / "trials.csv")
    sid = model_d["subject"]
    parts = [f"<section><h3>Subject {html.escape(str(sid))}</h3>"]
    keys = _SUBJECT_KEYS
    parts.append(_table([_marked(model_d, keys)], keys))
    parts.append(_trust(model_d))
    if model_d.get("ci"):
        ci = model_d["ci"]
        rows = [{"quantity": k, "lower": v["lower"], "upper": v["upper"]}
                for k, v in ci.items() if isinstance(v, dict) and "lower" in v]
        parts.append(f"<p>{ci['level']:.0%} bootstrap intervals ({ci['replicates']} "
                     f"replicates):</p>" + _table(rows, ("quantity", "lower", "upper")))
    for w in model_d.get("warnings", []):
        parts.append(f'<p class="warn">warning: {html.escape(str(w))}</p>')
    figs = []
    stem = figdir / str(sid)
    if {"theta_model_deg", "theta_deg"} <= set(trials.columns):
        figs.append(_figure(_png(plotting.plot_phase_vs_frequency(trials),
                                 Path(f"{stem}_fig05_phase")), "Fig. 5: phase"))
        figs.append(_figure(_png(plotting.plot_amplitude_vs_frequency(trials),
                                 Path(f"{stem}_fig06_amplitude")), "Fig. 6: amplitude"))
    if cohort is not None and (cohort / sid).is_dir():
        data = read_subject(cohort / sid)
        t0 = data.trials[0]
        fs = data.fs
        plat = extract_sinusoid(t0.platform, fs, band=DEFAULT_PLATFORM_BAND_HZ)
        band = tuple(model_d.get("options", {}).get("cop_band_hz", (0.25, 1.2)))
        cop = extract_sinusoid(t0.cop, fs, band=band)
        t = np.arange(t0.cop.size) / fs
        figs.insert(0, _figure(_png(plotting.plot_extraction(t, t0.platform, t0.cop, plat,
                                                              cop),
                                    Path(f"{stem}_fig01_extraction")),
                               f"Fig. 1: trial {t0.name}"))
        try:
            model = PLLModel.from_dict(model_d)
            sims = [(f"trial {t.name}", model.simulate(t.platform - t.platform.mean(), fs))
                    for t in data.trials]
            f_by_trial = dict(zip(trials["trial"].astype(str), trials["f_platform_hz"]))
            for (_, r), t in zip(sims, data.trials):
                for f0 in _COMMON_HZ:
                    if model.g is not None and abs(f_by_trial.get(str(t.name), np.nan) - f0) \
                            < _COMMON_TOL_HZ:
                        common[f0].append((sid, SimpleNamespace(time=r.time, F=r.F)))
            figs.append(_figure(_png(plotting.plot_smoothed_frequency(sims),
                                     Path(f"{stem}_fig03_frequency")),
                                "Fig. 3: smoothed PLL frequency"))
            figs.append(_subject_capture_map(model, trials, Path(f"{stem}_capture_map")))
        except PllswayInputError:
            pass
    parts.append("".join(figs) + "</section>")
    trials["subject"] = sid
    return "".join(parts), [trials, model_d]


def _capture_grid(model: PLLModel, trials=None):
    """Axes of a capture map (`pllsway.model.capture.capture_grid`) holding every trial."""
    from .plotting import amplitude_column

    if trials is None or not len(trials):
        return capture_grid(model.f_q_hz)
    return capture_grid(model.f_q_hz, trial_freqs=trials["f_platform_hz"],
                        trial_amplitudes=trials[amplitude_column(trials)])


def _subject_capture_map(model: PLLModel, trials, path: Path) -> str:
    """The model's capture map with the subject's trials on it (locked: filled)."""
    from . import plotting

    F, A = _capture_grid(model, trials)
    cmap = capture_map(model, F, A, duration_s=40.0)
    return _figure(_png(plotting.plot_capture_map(cmap, trials=trials), path),
                   "Capture map of the model, with the measured trials")


def _common_frequency_figure(common: dict, figdir: Path) -> str:
    """Fig. 3 as in the paper: F(t) of every subject's model at 0.5 and 0.75 Hz."""
    import matplotlib.pyplot as plt

    from . import plotting

    if not any(common.values()):
        return ""
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.6), layout="constrained", sharey=True)
    for ax, f0 in zip(axes, _COMMON_HZ):
        plotting.plot_smoothed_frequency(common[f0], ax=ax)
        ax.axhline(f0, color="k", lw=0.8, ls="--")
        ax.set_title(f"Smoothed PLL frequency, platform at {f0:g} Hz")
    return _figure(_png(fig, figdir / "fig03_common_frequencies"),
                   "Fig. 3: every subject's model at 0.5 and 0.75 Hz")


def _cohort_figures(all_trials: pd.DataFrame, models: list, figdir: Path,
                    common: dict) -> str:
    from . import plotting

    out = [_common_frequency_figure(common, figdir)]
    taus = {m["subject"]: m.get("tau_d_s") for m in models}
    f7 = plotting.plot_phase_vs_lambda(all_trials)
    s7 = f7.stats
    out.append(_figure(_png(f7, figdir / "fig07_phase_vs_lambda"),
                       f"Fig. 7 (r2: CoP {s7['CoP'][2]:.2f}, PLL {s7['PLL'][2]:.2f})"))
    f8 = plotting.plot_gain(all_trials)
    s8 = f8.stats
    out.append(_figure(_png(f8, figdir / "fig08_gain"),
                       f"Fig. 8 (r2: CoP {s8['CoP'][2]:.2f}, PLL {s8['PLL'][2]:.2f})"))
    out.append(_figure(_png(plotting.plot_residual_phase(all_trials, taus),
                            figdir / "fig09_residual_phase"), "Fig. 9"))
    usable = sorted((m for m in models if m.get("g") and m.get("A_f")),  # adequate first
                    key=lambda m: (m.get("adequacy") or {}).get("verdict") != "adequate")
    if usable:
        model = PLLModel.from_dict(usable[0])
        out.append(_figure(_png(plotting.plot_dual_frequency(dual_frequency_response(model)),
                                figdir / "fig10_dual_frequency"),
                           f"Fig. 10: subject {usable[0]['subject']}"))
        F, A = _capture_grid(model)
        cmap = capture_map(model, F, A, duration_s=40.0)
        out.append(_figure(_png(plotting.plot_capture_map(cmap), figdir / "capture_map"),
                           f"Capture map: subject {usable[0]['subject']}"))
        claims = check_claims(cmap)
        out.append("<h3>The paper's observations A-D on this model</h3><ul>" + "".join(
            f'<li class="{"pass" if c["passed"] else "fail"}">{c["claim"]}: '
            f'{"pass" if c["passed"] else "fail"} ({html.escape(c["detail"])})</li>'
            for c in claims) + "</ul>")
    return "".join(out)


def _observations(all_trials: pd.DataFrame, models: list) -> str:
    """The paper's observations C and D tested on the cohort's locked trials."""
    from .plotting import amplitude_column, locked_mask

    if not len(all_trials):
        return ""
    df = all_trials[locked_mask(all_trials)]
    rows = [{"subject": r["subject"], "f_platform_hz": r["f_platform_hz"],
             "A_platform": r[amplitude_column(df)], "theta_deg": r["theta_deg"],
             "locked": True} for _, r in df.iterrows()]
    out = observation_tests(rows, {str(m["subject"]): m for m in models})
    c, d = out["C"], out["D"]

    def line(name, text, p):
        css = "warn" if p is None else ("pass" if p < 0.05 else "fail")
        shown = "not testable" if p is None else f"p = {p:.3g}"
        return f'<li class="{css}">{name}: {html.escape(text)} ({shown})</li>'

    return ("<h3>Observations C and D on the cohort's locked trials</h3><ul>"
            + line("C", f"the residual phase has the sign of F_q - f in {c['agree']} of "
                        f"{c['n']} trials (one-sided binomial test)", c["p"])
            + line("D", f"its magnitude against the platform amplitude within "
                        f"{d['groups']} frequency group(s), {d['n']} trials: Kendall tau "
                        + (f"{d['tau']:.2f}" if d["tau"] is not None else "-")
                        + " (one-sided, Stouffer)", d["p"])
            + "</ul><p class='note'>With the paper's method tau_d is fitted to the same "
              "phases, so C is lenient; see docs/trust.md.</p>")


def _phase_stats(all_trials: pd.DataFrame) -> str:
    from .plotting import locked_mask

    rows = []
    locked = all_trials[locked_mask(all_trials)] if len(all_trials) else all_trials
    for f0, grp in locked.groupby(locked["f_platform_hz"].round(2)):
        rows.append({"f_platform_hz": float(f0), "n": len(grp),
                     "circular_mean_deg": circular_mean_deg(grp["theta_deg"]),
                     "circular_std_deg": circular_std_deg(grp["theta_deg"])})
    return _table(rows, ("f_platform_hz", "n", "circular_mean_deg", "circular_std_deg"))


def build_report(fit_dir, *, cohort=None, out=None) -> Path:
    """Write fit_dir/report.html (and the figure files in fit_dir/figures)."""
    fit_dir = Path(fit_dir)
    if not (fit_dir / "table.csv").is_file():
        raise PllswayInputError("no table.csv: not the output folder of pllsway fit",
                                source=fit_dir)
    if cohort is None and (fit_dir / RUN_MARKER).is_file():
        c = json.loads((fit_dir / RUN_MARKER).read_text()).get("cohort")
        cohort = Path(c) if c and Path(c).is_dir() else None
    figdir = fit_dir / "figures"
    figdir.mkdir(exist_ok=True)
    table = read_table(fit_dir / "table.csv")
    sections, trial_frames, models = [], [], []
    common = {f0: [] for f0 in _COMMON_HZ}
    for sub in sorted(p for p in fit_dir.iterdir() if (p / "model.json").is_file()):
        text, (trials, model_d) = _subject_section(sub, cohort, figdir, common)
        sections.append(text)
        trial_frames.append(trials)
        models.append(model_d)
    all_trials = pd.concat(trial_frames, ignore_index=True) if trial_frames else pd.DataFrame()
    method = html.escape(str(models[0].get("method", "?"))) if models else "?"
    doc = [f"<!DOCTYPE html><html><head><meta charset='utf-8'><title>pllsway report</title>"
           f"<style>{_STYLE}</style></head><body>",
           f"<h1>PLL model of sway: cohort report</h1><p>pllsway {__version__}, method "
           f"{method}; conventions: theta = psi_cop - phi_platform - 90 deg (negative: the CoP "
           f"lags), A_f in rad/s per platform unit; Schilling &amp; Robinson, IEEE TNSRE "
           f"18(3), 2010.</p>",
           "<h2>Table I</h2>", _table_i(table),
           "<h2>Phase shifts by frequency (circular statistics)</h2>", _phase_stats(all_trials),
           "<h2>Cohort figures</h2>", _cohort_figures(all_trials, models, figdir, common),
           _observations(all_trials, models),
           "<h2>Subjects</h2>", *sections, _SELF_CHECK, "</body></html>"]
    path = Path(out) if out else fit_dir / "report.html"
    atomic_write_text(path, "\n".join(doc))
    return path
