"""`pllsway report DIR`: one self-contained report.html for a fitted cohort.

The report shows exactly the subjects of the fit in DIR (those table.csv lists, read with
`pllsway.app.results.read_fit`). Everything is embedded (figures as compressed WebP,
styles inline): the file opens offline and can be shared alone; each subject's detail is
folded. Beside it, figures/ holds every figure at full quality in the formats asked for
(`REPORT_FORMATS`: PNG at `DEFAULT_DPI`, SVG, and figures.pdf with all of them, a page
each; PNG only by default). Each figure is drawn once; the embedded copy is resampled
from the PNG's picture. Every piece of text that comes from input files (subject ids,
warnings, metadata) is HTML-escaped.
"""

from __future__ import annotations

import base64
import contextlib
import functools
import html
import io
import re
import shutil
from pathlib import Path
from types import SimpleNamespace

import numpy as np

from ..defaults import DEFAULT_REPORT_FORMATS, REPORT_FORMATS
from ..errors import PllswayInputError
from ..io.atomic import atomic_write_bytes, atomic_write_text
from ..io.fit_files import TABLE_FILE, read_table
from ..io.fit_folder import (
    FIGURES_DIR,
    FIGURES_PDF,
    REPORT_FILE,
    figures_folder,
    output_lock,
    replace_figures,
    stage_folder,
)
from ..io.outputs import check_subject_id
from ..model.capture import CLAIM_NAMES, paper_claims
from ..model.dual import dual_frequency_response
from ..model.pll import PLLModel
from ..study.inclusion import model_kept
from ..study.table import (
    UNDETERMINED,
    with_verdicts,
)
from .figstyle import DEFAULT_DPI, figure_bytes, figure_raster, png_bytes
from .report_html import (
    SUBJECT_KEYS,
    escape,
    html_table,
    intervals_html,
    marked_values,
    page,
    trust_html,
    warnings_html,
)
from .results import read_fit
from .run import warm_fitting
from .workers import WorkerPool, check_jobs, share_tasks, usable_cores

__all__ = ["build_report", "drawing_workers", "FIGURE_FILES", "EMBED_DPI", "SUBJECT_EMBED_DPI",
           "report_jobs"]

#: Cohort figure files written to figures/ (PNG and SVG); per subject also
#: SUBJECT_fig01_extraction, _fig03_frequency, _fig05_phase, _fig06_amplitude, _capture_map.
FIGURE_FILES = {
    "fig03_common_frequencies": "Fig. 3: every subject's model at the shared frequencies",
    "fig07_phase_vs_lambda": "Fig. 7: phase shift against normalised frequency",
    "fig08_gain": "Fig. 8: amplitude gain against frequency",
    "fig09_residual_phase": "Fig. 9: residual phase against amplitude",
    "fig10_dual_frequency": "Fig. 10: single and dual-frequency PSD",
    "capture_map": "Capture-range map of one subject's model",
    "responses_by_condition": "Gain and phase per frequency and condition",
    "responses_by_group": "Gain and phase per frequency and group",
}

#: What each figure draws and from which equation, said after its caption in report.html
#: (for readers, and as the image's text for screen readers), by the end of its file name.
FIGURE_TEXT = {
    "fig01_extraction": "CoP and platform over four platform cycles with their extracted "
                        "sinusoids (eq. 5-10: the cross-correlation of eq. 5-8 and the "
                        "amplitude and phase of eq. 9-10); below, the whole record",
    "fig03_frequency": "the smoothed frequency F(t) of the model's oscillator (x_F / 2 pi, "
                       "Fig. 4) simulated on each trial's platform; dotted: the platform "
                       "frequencies",
    "fig03_common_frequencies": "the smoothed frequency F(t) of each model simulated at a "
                                "platform frequency two or more subjects share; dashed: the "
                                "platform",
    "fig05_phase": "measured phase shift theta of each trial against its platform frequency "
                   "(filled: locked, hollow: not), the simulated model at each trial "
                   "(crosses) and eq. 15 with the delay at each trial amplitude inside its "
                   "hold-in range of eq. 16 (the bars at the bottom; outside it no lock is "
                   "predicted)",
    "fig06_amplitude": "measured CoP amplitude B of each trial against its platform "
                       "frequency, the simulated model at each trial (crosses) and eq. 23 at "
                       "each trial amplitude inside its hold-in range (the bars at the bottom)",
    "fig07_phase_vs_lambda": "phase shift of the locked trials, measured and simulated, "
                             "against the normalised frequency lambda of eq. 29, with "
                             "least-squares lines",
    "fig08_gain": "amplitude gain B/A of the locked trials, measured and simulated, against "
                  "platform frequency, with least-squares lines",
    "fig09_residual_phase": "residual phase theta + omega tau_d (eq. 30) of the locked "
                            "trials against platform amplitude, a series per shared "
                            "frequency: observations C (its sign) and D (its size)",
    "fig10_dual_frequency": "Welch power spectral density of the model's CoP driven at 0.5 "
                            "Hz, at 0.9 Hz and at both: the response to both is not the sum "
                            "of the two (no superposition)",
    "responses_by_condition": "each condition's geometric-mean gain B/A and circular-mean "
                              "phase over its participants at every platform frequency, with "
                              "Student's 95 % intervals (docs/statistics.md)",
    "responses_by_group": "each group's geometric-mean gain B/A and circular-mean phase over "
                          "its participants at every platform frequency, with Student's 95 % "
                          "intervals (docs/statistics.md)",
    "capture_map": "the steady-state phase shift where the simulated model locks, over a "
                   "grid of platform frequency and amplitude (hatched: no lock), with the "
                   "hold-in edges of eq. 16 dashed",
}


CLAIMS_TEXT = ("The paper's observations A-D are properties of the model that the paper "
               "states and its data show. They are checked here by simulating this one model "
               "over the capture map's grid: a check of the fitted model, not a test of the "
               "cohort's data (observations C and D on the data are tested below).")


def figure_text(stem: str) -> str:
    """`FIGURE_TEXT` of a figure file's stem ("S1_fig05_phase", "fig08_gain"), or ""."""
    for key, text in FIGURE_TEXT.items():
        if stem == key or stem.endswith("_" + key):
            return text
    return ""


#: Resolution of the figures embedded in report.html, dpi: the few cohort figures, and the
#: many subject figures. Embedded copies are reduced to a 32-colour palette and stored as
#: lossless WebP, so that a report of 100 subjects stays under 5 MB (about 45 kB a subject);
#: the files in figures/ keep full quality.
EMBED_DPI = 80
SUBJECT_EMBED_DPI = 60
_EMBED_COLOURS = 32

class _Figures:
    """Draws each figure once, writes it to figures/ in the chosen `formats` (PNG from that
    drawing, SVG and a page of one PDF reusing its layout), keeps a reduced copy to embed,
    and closes it (a report of many subjects holds one figure at a time). A figure with
    nothing to draw (`pllsway.app.figstyle.empty_panel`) gets no file: the report says why
    in its place."""

    def __init__(self, folder: Path, dpi: int, formats=DEFAULT_REPORT_FORMATS):
        self.folder, self.dpi, self.formats = folder, dpi, tuple(formats)
        #: stems of the figures not drawn, since they had nothing to show
        self.skipped: list = []
        self._pdf = self._pdf_buf = None
        if "pdf" in self.formats:
            from matplotlib.backends.backend_pdf import PdfPages

            self._pdf_buf = io.BytesIO()
            self._pdf = PdfPages(self._pdf_buf, metadata={"CreationDate": None,
                                                          "Producer": None, "Creator": None})

    @property
    def writes_files(self) -> bool:
        """Whether figures/ gets any file (else figures only embedded are drawn)."""
        return bool(self.formats)

    def add(self, fig, stem: str, caption: str, embed_dpi: int = EMBED_DPI,
            wide: bool = False) -> str:
        import matplotlib.pyplot as plt

        reason = getattr(fig, "empty_reason", None) if len(fig.axes) == 1 else None
        if reason:  # a panel that only says why: no file, a line in the report instead
            plt.close(fig)
            self.skipped.append(stem)
            return (f"<p class='note'>{html.escape(caption)}: not drawn, "
                    f"{html.escape(reason)} (no figure file).</p>")
        small = _compressed_webp(self._write(fig, stem, embed_dpi))
        plt.close(fig)
        b64 = base64.b64encode(small).decode("ascii")
        css = ' class="wide"' if wide else ""
        text = figure_text(stem)
        # the picture's alt is its caption's title; the figcaption, which a screen reader
        # reads with the figure, says what it draws
        long = f"{caption}. {text[0].upper()}{text[1:]}." if text else caption
        return (f'<figure{css}><img alt="{html.escape(caption)}" '
                f'src="data:image/webp;base64,{b64}">'
                f"<figcaption>{html.escape(long)}</figcaption></figure>")

    def _write(self, fig, stem: str, embed_dpi: int | None = None):
        """Write `fig`'s files; its picture at `embed_dpi` (None: no picture needed)."""
        image = None
        if "png" in self.formats:
            image = figure_raster(fig, self.dpi)
            atomic_write_bytes(self.folder / f"{stem}.png", png_bytes(image, self.dpi))
        if embed_dpi is not None:  # resampled down from the PNG's picture when it has one
            image = (_reduced(image, fig, embed_dpi) if image is not None
                     and self.dpi >= embed_dpi else figure_raster(fig, embed_dpi))
        if "svg" in self.formats:
            atomic_write_bytes(self.folder / f"{stem}.svg", figure_bytes(fig, "svg", self.dpi))
        if self._pdf is not None:
            self._pdf.savefig(fig)
        return image

    def write_only(self, fig, stem: str) -> None:
        """Write `fig` to figures/ and the PDF without embedding it; closes it."""
        import matplotlib.pyplot as plt

        self._write(fig, stem)
        plt.close(fig)

    def pdf(self) -> bytes | None:
        """The PDF of every figure added, a page each (closes it); None when not asked."""
        if self._pdf is None or self._pdf_buf is None:
            return None
        self._pdf.close()
        return self._pdf_buf.getvalue()


def _reduced(image, fig, dpi: int):
    """`image`, drawn at a higher resolution, resampled to the size of `fig` at `dpi`: one
    drawing instead of two. Each pixel is the mean of the pixels it covers (a box filter):
    text reads more clearly than in a drawing at `dpi`, and the embedded WebP stays about
    as small (a Lanczos filter's sharper edges made it half as large again)."""
    from PIL import Image

    w, h = fig.get_size_inches() * dpi
    return image.resize((max(1, int(w)), max(1, int(h))), Image.Resampling.BOX)


def _compressed_webp(image) -> bytes:
    """`image` (RGB) reduced to a `_EMBED_COLOURS` palette and stored as lossless WebP (line art
    loses nothing visible; WebP is about 15 % smaller than the optimised PNG)."""
    from PIL import Image

    im = image.quantize(colors=_EMBED_COLOURS, method=Image.Quantize.MEDIANCUT,
                     dither=Image.Dither.NONE)
    buf = io.BytesIO()
    im.save(buf, format="WEBP", lossless=True, quality=100, method=4)
    return buf.getvalue()


def _stem(sid: str) -> str:
    """A file-name stem for a subject's figures: its id when that is a plain name, else
    the id with every other character replaced and a hash of it (no path can be built
    from what a file says)."""
    import hashlib

    try:
        return check_subject_id(sid)
    except PllswayInputError:
        safe = re.sub(r"[^A-Za-z0-9_.=+@-]", "_", sid)[:60].lstrip(".") or "subject"
        return f"{safe}-{hashlib.sha256(sid.encode('utf-8')).hexdigest()[:8]}"


def _frequency_runs(simulations) -> list:
    """F(t) of each of `simulations` (`SubjectFit.simulate_trials`) with its platform
    frequency, for the cohort's Fig. 3: only F(t) is kept, a whole simulation is ~1 MB."""
    return [(f, SimpleNamespace(time=r.time, F=r.F)) for _, f, r in simulations]


def _cohort_runs(fit) -> dict:
    """`_frequency_runs` of every subject with a model and records that can be read, by
    subject (the runs `_subject_section` keeps, computed apart from the drawing)."""
    out = {}
    for sid, sf in fit.subjects.items():
        if sf.model is None or (sf.source is None and sf.data is None):
            continue
        try:
            data = sf.read_data()
        except PllswayInputError:
            continue
        out[sid] = _frequency_runs(sf.simulate_trials(data=data))
    return out


def _subject_section(sf, figs: _Figures, common: dict | None) -> str:
    """One subject's folded HTML; adds its model's F(t) by trial frequency to `common`
    (unless None)."""
    rec, sid = sf.record, sf.subject
    stem = _stem(sid)
    verdict = (rec.get("adequacy") or {}).get("verdict") or UNDETERMINED
    n_warn = len(sf.warnings)
    who = ", ".join(f"{k} {rec[k]}" for k in ("participant", "condition", "group")
                    if rec.get(k) and not (k == "participant" and rec[k] == sid))
    head = (f"Subject {escape(sid)}{' (' + escape(who) + ')' if who else ''}: "
            f"{escape(rec.get('n_locked', '?'))} of "
            f"{escape(rec.get('n_trials', '?'))} trials locked; adequacy {escape(verdict)}; "
            f"{n_warn} warning(s)")
    parts = [f'<details id="subject-{escape(sid)}"><summary>{head}</summary>',
             html_table([marked_values(rec)], SUBJECT_KEYS), trust_html(rec), intervals_html(rec),
             "<h4>Warnings</h4>", warnings_html(sf.warnings)]
    out = []
    data = None

    def add(fig, name, caption):
        return figs.add(fig, name, caption, embed_dpi=SUBJECT_EMBED_DPI)

    unread = None
    if sf.source is not None or sf.data is not None:
        try:
            data = sf.read_data()
        except PllswayInputError as exc:  # the records changed since the fit
            unread = str(exc)
    if data is not None:
        out.append(add(sf.plot_extraction(0, data=data), f"{stem}_fig01_extraction",
                       f"Fig. 1: subject {sid}, trial {data.trials[0].name}"))
    out.append(add(sf.plot_phase(), f"{stem}_fig05_phase", f"Fig. 5: subject {sid}"))
    out.append(add(sf.plot_amplitude(), f"{stem}_fig06_amplitude",
                        f"Fig. 6: subject {sid}"))
    if data is not None and sf.model is not None:
        sims = sf.simulate_trials(data=data)
        if common is not None:
            common[sid] = _frequency_runs(sims)
        # written to figures/ and the PDF, not embedded: the cohort Fig. 3 shows the
        # subjects at their shared frequencies, and the report stays small
        if figs.writes_files:
            figs.write_only(sf.plot_frequency(simulations=sims), f"{stem}_fig03_frequency")
            parts.append(f"<p class='note'>Fig. 3 of this subject (the model on each "
                         f"trial's platform): {_file_of(stem + '_fig03_frequency', figs)}"
                         f"</p>")
    if sf.model is not None:
        from .plotting import plot_capture_map

        out.append(add(plot_capture_map(sf.capture_map(), trials=sf.trials,
                                        who=f"subject {sid}, method {sf.method}"),
                            f"{stem}_capture_map",
                            f"Capture map of subject {sid}'s model, with the measured trials"))
    if unread is not None:
        parts.append(f"<p class='warn'>the records could not be read again ({escape(unread)}): "
                     f"no Fig. 1 and Fig. 3</p>")
    elif data is None:
        parts.append("<p class='note'>the cohort folder is not known or not found: Fig. 1 "
                     "and Fig. 3 need the records (pllsway report --cohort)</p>")
    return "".join(parts + out) + "</details>"


#: A drawing worker's report: its job (`_job`), fit and figure writer, set on its first part.
_WORKER: dict = {}


def warm_drawing() -> None:
    """In a new drawing worker: draw with Agg, and load now what every report needs (pyplot,
    the compiled simulation and the design of its smoothing filter, ~1 s together), so that
    workers started ahead of their report (`drawing_workers`) are ready when it comes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot  # noqa: F401

    PLLModel(tau_d_s=0.2, f_q_hz=0.5, A_q_mm=1.0, phi_q_rad=0.0, tau_f_s=1.0, A_f=1.0,
             g=None).simulate(np.zeros(100), 100.0)


def _job(fit_dir: Path, cohort, figs: _Figures) -> tuple:
    """What a worker needs to draw parts of one report (small: it goes through a pipe),
    with a token of its own: a worker reads the fit again for each report, even of the same
    folder (it may have been fitted again in between)."""
    import uuid

    return (uuid.uuid4().hex, Path(fit_dir), cohort, figs.folder, figs.dpi, figs.formats)


def _worker_part(job: tuple, i: int) -> str:
    """In a worker: part `i` of the report `job` (`_report_part`), without the F(t) runs
    (the Fig. 3 part simulates its own).

    The worker reads the fit folder itself, once a report, rather than being handed the
    parent's fit: a spawned process gets its arguments through a pipe, and an argument
    larger than the pipe's buffer (a cohort's fit is ~0.1 MB) holds the parent until the
    child has imported pllsway, so the workers would start one after the other.
    """
    if _WORKER.get("job") != job:
        _, fit_dir, cohort, folder, dpi, formats = job
        fit = read_fit(fit_dir)
        _WORKER.update(job=job, fit=fit if cohort is None else fit.with_cohort(cohort),
                       figs=_Figures(folder, dpi, formats))
    return _report_part(_WORKER["fit"], _WORKER["figs"], i, runs=False)[0]


def warm_fitting_and_drawing() -> None:
    """`warm_fitting`, then `warm_drawing`: a worker that fits a cohort, then draws it."""
    warm_fitting()
    warm_drawing()


def drawing_workers(workers: int, *, fitting: bool = False) -> WorkerPool:
    """Start `workers` processes that draw reports, now, for ``build_report(workers=...)``.

    A worker takes ~2 s to start (Python, matplotlib and pllsway imported, the compiled
    simulation loaded: `warm_drawing`). Started before other work (as ``pllsway demo``
    starts them before it synthesises and fits its cohort), that time is spent on an idle
    core instead of being waited for; the report is drawn by them and this process together
    (`pllsway.app.workers`). End them when done (``with drawing_workers(1) as w: ...``).

    Parameters
    ----------
    workers : int
        Processes beside this one (a report of ``report_jobs`` processes uses one fewer).
    fitting : bool, optional
        They fit the cohort first (``run_cohort(..., workers=...)``): each is ready only
        once it has loaded what a fit needs too (`pllsway.app.run.warm_fitting`).

    Returns
    -------
    pllsway.app.workers.WorkerPool
    """
    return WorkerPool(workers, warm=warm_fitting_and_drawing if fitting else warm_drawing)


#: The parts of a report besides its subjects' (0, 1, ...): the cohort figures after Fig. 3,
#: and the cohort's Fig. 3 (`_report_part`).
_COHORT_PART, _FIG3_PART = -1, -2


def _report_part(fit, figs, i: int, runs: bool = True) -> tuple:
    """Subject `i`'s section and (when `runs`) its F(t) runs, or the cohort figures after
    Fig. 3 (`_COHORT_PART`), or Fig. 3 from each subject's simulations (`_FIG3_PART`):
    ``(html, {subject: runs})``."""
    if i == _COHORT_PART:
        return _cohort_figures(fit, figs), {}
    if i == _FIG3_PART:
        return _common_frequency_figure(_cohort_runs(fit), figs, fit), {}
    common: dict | None = {} if runs else None
    return _subject_section(list(fit.subjects.values())[i], figs, common), common or {}


def report_jobs(n_subjects: int, formats) -> int:
    """Processes that draw a report by default: every core, up to one a part (a subject's,
    Fig. 3 and the cohort's other figures); 1 when figures.pdf is asked for (its pages are
    added in order, in one process). The workers take parts only once they have started
    (`pllsway.app.workers`), so a report too small to pay for them is drawn here.

    Parameters
    ----------
    n_subjects : int
        Subjects in the report.
    formats : sequence of str
        The figure files asked for (`REPORT_FORMATS`).
    """
    return 1 if "pdf" in formats else max(1, min(usable_cores(), n_subjects + 2))


def _pooled_parts(fit, job: tuple, figs: _Figures, workers: WorkerPool, wrap) -> tuple:
    """The HTML of every subject's part, of the cohort figures after Fig. 3, and of Fig. 3
    (`_report_part`), drawn here and by `workers`:
    ``([subject html, ...], cohort html, fig3 html)``.

    Fig. 3 is drawn from simulations of its own, a part like the others. The workers take
    parts from the front (the long cohort parts first), this process from the back.
    """
    parts = [_COHORT_PART, _FIG3_PART, *range(len(fit.subjects))]
    here = functools.partial(_drawn_here, fit, figs)
    there = functools.partial(_worker_part, job)
    html = dict(wrap(share_tasks(parts, here, there, workers)))
    later, fig3, *sections = [html[k] for k in range(len(parts))]
    return sections, later, fig3


def _drawn_here(fit, figs: _Figures, i: int) -> str:
    """Part `i` drawn in this process, as a worker draws it (`_worker_part`); with this
    process's matplotlib settings, where a worker has those of the matplotlibrc file (a
    notebook that changed rcParams may see its parts drawn its way)."""
    return _report_part(fit, figs, i, runs=False)[0]


def _kept_runs(common: dict, fit) -> tuple:
    """The runs of the subjects whose model the adequacy verdict keeps, the others' ids and
    the sentence that says how many are drawn."""
    not_kept = sorted(sid for sid in common if not model_kept(fit.subjects[sid].record))
    kept = {sid: runs for sid, runs in common.items() if sid not in not_kept}
    why = (f" ({len(kept)} of {len(fit.subjects)} subjects have a model that their "
           f"adequacy verdict keeps and records that could be read"
           + (f"; models not kept: {', '.join(not_kept)}" if not_kept else "") + ")")
    return kept, not_kept, why


def _shared_frequencies(items) -> tuple:
    """The frequency group of each run, and up to three groups that two or more subjects
    share, the most shared first."""
    from .plotting import frequency_groups

    groups = frequency_groups([f for _, f, _ in items])
    subjects_at = {g: {items[i][0] for i in np.flatnonzero(groups == g)} for g in set(groups)}
    shared = sorted((g for g, s in subjects_at.items() if len(s) >= 2),
                    key=lambda g: (-len(subjects_at[g]), g))[:3]
    return groups, shared, set().union(*(subjects_at[g] for g in shared))


def _common_frequency_figure(common: dict, figs: _Figures, fit) -> str:
    """Fig. 3 as in the paper: F(t) of every subject's model at the platform frequencies
    that two or more subjects share (up to three, the most shared first); only the models
    their adequacy verdict keeps (`pllsway.study.inclusion`)."""
    import matplotlib.pyplot as plt

    from .plotting import plot_smoothed_frequency

    common, not_kept, why = _kept_runs(common, fit)
    items = [(sid, f, r) for sid, runs in common.items() for f, r in runs]
    if not items:
        return f"<p class='note'>Fig. 3 (cohort): no model to draw{escape(why)}</p>"
    groups, shared, drawn = _shared_frequencies(items)
    if not shared:
        return (f"<p class='note'>Fig. 3 (cohort): no platform frequency is shared by two "
                f"subjects with a model{escape(why)}; each subject's own Fig. 3 is in its "
                f"section</p>")
    fig, axes = plt.subplots(1, len(shared), figsize=(5.2 * len(shared), 3.8),
                             layout="constrained", sharey=True, squeeze=False)
    for ax, g in zip(axes[0], sorted(shared)):
        runs = [(sid, r) for (sid, f, r), gi in zip(items, groups) if gi == g]
        ax.axhline(g, color="k", lw=0.8, ls="--", label=f"platform frequency {g:g} Hz")
        plot_smoothed_frequency([(f"subject {sid}", r) for sid, r in runs], ax=ax,
                                title=f"Fig. 3: every model at {g:g} Hz (simulated)")
    left_out = sorted(set(common) - drawn)
    caption = (f"Fig. 3: smoothed PLL frequency of each subject's model at "
               f"{', '.join(f'{g:g}' for g in sorted(shared))} Hz (dashed: the platform)"
               + (f"; not at these frequencies: {', '.join(left_out)}" if left_out else "")
               + (f"; models not kept by their adequacy verdict: {', '.join(not_kept)}"
                  if not_kept else ""))
    return figs.add(fig, "fig03_common_frequencies", caption, wide=len(shared) > 1)


def _claims_html(model: PLLModel, sid: str, trials, figs: _Figures) -> str:
    from .plotting import plot_capture_map

    cmap, claims = paper_claims(model)
    out = [figs.add(plot_capture_map(cmap, trials=trials, who=f"subject {sid}"), "capture_map",
                    f"Capture map: subject {sid} (the grid the claims are decided on)")]
    out.append(f"<h3>The paper's observations A-D on subject {escape(sid)}'s model</h3>"
               + "<p class='note'>" + escape(CLAIMS_TEXT) + "</p><ul>"
               + "".join(f'<li class="{"pass" if c["passed"] else "fail"}">{escape(c["claim"])}'
                         f' ({escape(CLAIM_NAMES[c["claim"]])}): '
                         f'{"pass" if c["passed"] else "fail"} ({escape(c["detail"])})</li>'
                         for c in claims) + "</ul>")
    return "".join(out)


#: Comparison columns the report shows.
_COMPARISON_SHOWN = ("f_hz", "quantity", "estimate", "ci_lower", "ci_upper", "p", "p_adjusted",
                     "n", "test")


def _levels_html(fit, figs: _Figures) -> str:
    """Conditions and groups: each one's responses, and the comparison of two
    (`CohortFit.compare`), for every kind of level with two or more; "" with none."""
    from .comparisons import response_trials

    trials = response_trials(fit) if fit.subjects else None
    out = []
    for by in ("condition", "group"):
        if trials is None or len({v for v in trials[by] if v}) < 2:
            continue
        n = len({v for v in trials[by] if v})
        out.append(figs.add(fit.plot_responses(by), f"responses_by_{by}",
                            f"{FIGURE_FILES[f'responses_by_{by}']}: {n} {by}s, every trial",
                            wide=True))
        if n != 2:
            out.append(f"<p class='note'>{n} {by}s: a comparison takes two of them, named "
                       f"(docs/statistics.md)</p>")
            continue
        table = fit.compare(by)
        a = table.attrs
        rows = [{c: ((f"{r[c]:.3g}" if np.isfinite(r[c]) else "") if isinstance(r[c], float)
                     else str(r[c])) for c in _COMPARISON_SHOWN}
                for r in table.to_dict("records")]
        out.append(f"<p>{escape(by)} {escape(a['levels'][1])} against "
                   f"{escape(a['levels'][0])} ({'paired' if a['paired'] else 'unpaired'}, "
                   f"every trial): gain as the ratio b/a, phase as b - a in deg (negative: "
                   f"{escape(a['levels'][1])} lags more), p_adjusted by Holm over the rows; "
                   f"intervals are empty where too few participants can exclude anything "
                   f"(pllsway compare writes comparisons.csv; docs/statistics.md)</p>"
                   + html_table(rows, _COMPARISON_SHOWN)
                   + "".join(f"<p class='note'>{escape(x)}</p>" for x in a["notes"]))
    return ("<h3>Conditions and groups</h3>" + "".join(out)) if out else ""


def _cohort_figures(fit, figs: _Figures) -> str:
    """The cohort's figures after Fig. 3 (conditions and groups, Fig. 7-10 and the claims'
    capture map)."""
    from .plotting import plot_dual_frequency, plot_gain, plot_phase_vs_lambda, plot_residual_phase

    method = ", ".join(sorted({sf.method for sf in fit.subjects.values()}))
    n = len(fit.subjects)

    def add(fig, key):
        note = getattr(fig, "left_out", "")
        # full width: their legends stand beside the axes (the text would be small)
        return figs.add(fig, key, f"{FIGURE_FILES[key]}: {n} subjects, method {method}"
                        + (f"; {note}" if note else ""), wide=True)

    out = [_levels_html(fit, figs), add(plot_phase_vs_lambda(fit), "fig07_phase_vs_lambda"),
           add(plot_gain(fit), "fig08_gain"), add(plot_residual_phase(fit), "fig09_residual_phase")]
    kept = [sf for sf in fit.subjects.values() if model_kept(sf.record)]
    usable = sorted((sf for sf in kept if sf.model is not None and sf.model.g is not None),
                    key=lambda sf: (sf.record.get("adequacy") or {}).get("verdict")
                    != "adequate")  # adequate models first, then indistinguishable ones
    if not usable:
        return "".join(out) + ("<p class='note'>Fig. 10 and the capture map: no subject has "
                               "a complete model (g of eq. 23 determined) that its adequacy "
                               "verdict keeps</p>")
    sf = usable[0]
    unit = sf.record.get("platform_unit") or "mm"
    verdict = (sf.record.get("adequacy") or {}).get("verdict") or UNDETERMINED
    out.append(figs.add(plot_dual_frequency(dual_frequency_response(sf.model), unit=unit,
                                            who=f"subject {sf.subject}'s model"),
                        "fig10_dual_frequency",
                        f"Fig. 10: subject {sf.subject}'s model (adequacy {verdict}; the "
                        f"first adequate subject with a complete model, else the first "
                        f"indistinguishable one; models not kept are never used)"))
    out.append(_claims_html(sf.model, sf.subject, sf.trials, figs))
    return "".join(out)



def _file_of(stem: str, figs: _Figures) -> str:
    """Where a figure written but not embedded is, escaped: its PNG, else its SVG, else its
    page of figures.pdf."""
    for fmt in ("png", "svg"):
        if fmt in figs.formats:
            return f"{FIGURES_DIR}/{escape(stem)}.{fmt}"
    return f"a page of {FIGURES_DIR}/{FIGURES_PDF}"


def _runs(parts) -> dict:
    """The F(t) runs of every subject's part, by subject."""
    return {sid: runs for _, c in parts for sid, runs in c.items()}


def _document(fit, fit_dir: Path, figs: _Figures, workers=None, cohort=None,
              progress=None) -> tuple:
    """The report's HTML lines (drawing every figure into `figs`, with `workers` when
    given) and the figures' PDF; `cohort` is the cohort folder given to `build_report`
    (None: the run marker's); `progress` wraps the parts as they are drawn."""
    wrap = progress or (lambda items: items)
    if workers is None:  # in the paper's order, as the pages of figures.pdf
        parts = [_report_part(fit, figs, i) for i in wrap(range(len(fit.subjects)))]
        sections = [h for h, _ in parts]
        fig3 = _common_frequency_figure(_runs(parts), figs, fit)
        cohort_figs = fig3 + _cohort_figures(fit, figs)
    else:
        sections, later, fig3 = _pooled_parts(fit, _job(fit_dir, cohort, figs), figs, workers,
                                              wrap)
        cohort_figs = fig3 + later
    rows = with_verdicts(read_table(fit_dir / TABLE_FILE),
                         {sid: f.record for sid, f in fit.subjects.items()})
    doc = page(fit, table_rows=rows, cohort_figures=cohort_figs,
               sections=sections, formats=figs.formats)
    return doc, figs.pdf()


def _check_formats(formats) -> tuple:
    if isinstance(formats, str):
        formats = [formats]
    formats = tuple(dict.fromkeys(formats))
    bad = [f for f in formats if f not in REPORT_FORMATS]
    if bad:
        raise PllswayInputError(f"formats={list(formats)!r}: {bad[0]!r} is not one of "
                                f"{', '.join(REPORT_FORMATS)}", parameter="formats")
    return formats


def _check_records(fit, missing_records: str) -> None:
    """PllswayInputError when the records the fit was made from are not found (the cohort
    folder the run marker names, or a subject's folder in it), unless `missing_records`
    is "skip": the report then goes on without Fig. 1 and Fig. 3 and says so."""
    if missing_records not in ("fail", "skip"):
        raise PllswayInputError(f"{missing_records=} must be 'fail' or 'skip'",
                                parameter="missing_records")
    named = fit.run.get("cohort")
    if missing_records == "skip" or not named:  # a fit made in memory names no records
        return
    if fit.cohort is None:
        what = f"the cohort folder the fit was made from ({named}) is not found"
    else:
        gone = [sid for sid, sf in fit.subjects.items() if sf.source is None]
        if not gone:
            return
        what = (f"subject folder(s) {', '.join(gone[:5])}{' ...' if len(gone) > 5 else ''} "
                f"are not in the cohort folder {fit.cohort}")
    raise PllswayInputError(
        f"{what}: Fig. 1 and Fig. 3 need the records. Give the folder (`cohort`), or ask "
        f"for a report without them (`missing_records`)", parameter="cohort")


def build_report(fit_dir, *, cohort=None, out=None, dpi: int = DEFAULT_DPI,
                 formats=DEFAULT_REPORT_FORMATS, jobs: int | None = None,
                 workers=None, missing_records: str = "fail", progress=None) -> Path:
    """Write fit_dir/report.html and the figure files in fit_dir/figures.

    Parameters
    ----------
    fit_dir : path-like
        The output folder of ``pllsway fit``.
    cohort : path-like, optional
        The cohort folder (default: the one the run marker names), for Fig. 1 and Fig. 3.
    out : path-like, optional
        Where report.html goes (default: in `fit_dir`).
    dpi : int, optional
        Resolution of the PNG files, dots per inch.
    formats : sequence of {"png", "svg", "pdf"}, optional
        The figure files to write: NAME.png, NAME.svg, and figures.pdf with every figure a
        page. Default PNG only (each figure drawn once: SVG and PDF draw it again and
        triple the time); empty for none (the report still embeds every figure).
    jobs : int, optional
        Most processes that draw, this one included (default and limit `report_jobs`:
        every core up to one a part, one when figures.pdf is asked for). The report is the
        same for any number. The workers are spawned, so a script that calls this with more
        than one job must do so under ``if __name__ == "__main__":``, as for any process
        pool (a notebook need not).
    workers : pllsway.app.workers.WorkerPool, optional
        Drawing processes started ahead (`drawing_workers`), used instead of starting
        new ones when the report is drawn by more than one process (`jobs`); they are left
        running for the caller to end. A pool that broke (a worker that died) draws
        nothing: this process draws its parts.
    missing_records : {"fail", "skip"}, optional
        What to do when the records the fit names (its cohort folder, a subject's folder)
        are not found: "fail" (default; a report without its Fig. 1 and Fig. 3 should not
        pass unnoticed) raises PllswayInputError, "skip" writes the report without them and
        says so in it.
    progress : callable, optional
        Wraps the report's parts (each subject's, and the cohort's figures when more than
        one process draws) as they are drawn: a tqdm bar, for example (the command line
        shows one on a terminal).

    Returns
    -------
    Path
        The report.
    """
    if not isinstance(dpi, int) or not 50 <= dpi <= 1200:
        raise PllswayInputError(f"dpi={dpi!r} must be a whole number from 50 to 1200",
                                parameter="dpi")
    formats = _check_formats(formats)
    if jobs is not None:
        check_jobs(jobs)
    fit_dir = Path(fit_dir)
    if not fit_dir.is_dir():
        raise PllswayInputError("no such folder: not the output folder of a pllsway fit",
                                source=fit_dir)
    # one writer at a time: a report beside another, or beside a fit of the same folder,
    # would mix their figures
    with output_lock(fit_dir, parameter=None):
        return _report_locked(fit_dir, out, dpi, formats, jobs, cohort, workers,
                              missing_records, progress)


def _report_locked(fit_dir: Path, out, dpi, formats, jobs, cohort, workers,
                   missing_records, progress=None) -> Path:
    """`build_report` once it holds the lock on `fit_dir`."""
    fit = read_fit(fit_dir)
    pooled = report_jobs(len(fit.subjects), formats)
    jobs = pooled if jobs is None else min(jobs, pooled)
    if cohort is not None:
        fit = fit.with_cohort(cohort)
    _check_records(fit, missing_records)
    figdir = figures_folder(fit_dir)
    # the figures are drawn into a sibling folder and moved in at the end: a report that
    # fails half-way leaves the earlier figures, not a mix
    stage = stage_folder(figdir)
    figs = _Figures(stage, dpi, formats)
    try:
        with contextlib.ExitStack() as stack:
            if jobs < 2:
                workers = None  # drawn in this process
            elif workers is None:
                workers = stack.enter_context(drawing_workers(jobs - 1))
            doc, pdf = _document(fit, fit_dir, figs, workers, cohort, progress)
        if pdf is not None:
            atomic_write_bytes(stage / FIGURES_PDF, pdf)
    except BaseException:
        shutil.rmtree(stage, ignore_errors=True)
        raise
    replace_figures(stage, figdir)
    path = Path(out) if out else fit_dir / REPORT_FILE
    atomic_write_text(path, "\n".join(doc))
    return path

