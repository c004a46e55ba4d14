"""The results of a fit that show themselves: `SubjectFit` and `CohortFit`, and `read_fit`.

What a result holds is what its files hold: a `SubjectFit` is built from the text of its
model.json and trials.csv, and `CohortFit` from that of table.csv, so a fit saved and read
back compares equal to the one in memory, and `CohortFit.save` writes the same bytes as
``pllsway fit``. The in-memory fit also keeps the estimate itself (`SubjectFit.estimate`),
which a fit read from files does not have. The fits are made by `pllsway.app.fitting`.

Examples
--------
>>> import pllsway
>>> fit = pllsway.read_fit("demo-output/fit")                 # doctest: +SKIP
>>> fit.table[["tau_d_s", "f_q_hz", "A_f"]]                  # doctest: +SKIP
>>> fit.subjects["S1"].plot_phase()                           # doctest: +SKIP
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..defaults import DEFAULT_PLATFORM_BAND_HZ
from ..errors import PllswayInputError
from ..fit.bootstrap import interval_remarks
from ..fit.data import SubjectData
from ..io.cohort_folder import read_subject
from ..io.fit_files import (
    MODEL_FILE,
    TABLE_FILE,
    TRIALS_FILE,
    parse_table,
    parse_trials,
    read_subject_fit_texts,
    subject_fit_texts,
    table_text,
    write_fit_texts,
)
from ..io.fit_folder import (
    ERRORS_FILE,
    POPULATION_FILE,
    check_fit_output,
    clear_fit_outputs,
    cohort_fields,
    output_lock,
    read_fit_folder,
    unquoted,
)
from ..io.outputs import csv_text, prepare_output_dir, write_run_marker
from ..model.pll import PLLModel
from ..parameters import PARAMETERS
from ..signal.sinusoids import extract_sinusoid
from ..study.table import (
    SUMMARY_ROWS,
    check_table_subjects,
    format_table,
    format_value,
    table_row,
    table_with_summary,
    warning_counts,
    warning_summary,
    with_verdicts,
)

__all__ = ["SubjectFit", "CohortFit", "read_fit"]


@dataclass(frozen=True, eq=False)
class SubjectFit:
    """One subject's fit, as its files hold it: model.json (`record`) and trials.csv.

    Attributes
    ----------
    record : dict
        The contents of model.json (docs/data-dictionary.md: every key, unit and equation).
    trials : pandas.DataFrame
        trials.csv: one row per trial, units in the column names.
    texts : dict
        The files' text by name (what `CohortFit.save` writes).
    estimate : SubjectEstimate or None
        The fit itself (measurements, identification, evaluation, intervals) when it was
        made in this session; None for a fit read from files.
    source : Path or None
        The subject's cohort folder, when known (`plot_extraction` reads the trial there).
    data : SubjectData or None
        The records fitted, when the fit was made in this session.

    Two fits are equal when their files are.
    """

    record: dict
    trials: Any
    texts: dict = field(repr=False)
    estimate: object = field(default=None, repr=False)
    source: Path | None = None
    data: SubjectData | None = field(default=None, repr=False)
    read_options: dict = field(default_factory=dict, repr=False)

    @classmethod
    def from_texts(cls, texts: dict, **extra) -> "SubjectFit":
        """A fit from the text of its model.json and trials.csv (`extra`: the other
        attributes)."""
        return cls(record=json.loads(texts[MODEL_FILE]), trials=parse_trials(
            texts[TRIALS_FILE]), texts=dict(texts), **extra)

    @classmethod
    def from_estimate(cls, estimate, *, inputs=None, source=None, data=None,
                      extra=None) -> "SubjectFit":
        """A fit from a `SubjectEstimate` (`pllsway.fit.pipeline.estimate_with_intervals`),
        with `extra` keys of model.json (``design_precision``)."""
        return cls.from_texts(subject_fit_texts(estimate, inputs, extra), estimate=estimate,
                              source=source, data=data)

    @classmethod
    def read(cls, folder, *, source=None) -> "SubjectFit":
        """A fit from a subject's output folder (model.json and trials.csv)."""
        return cls.from_texts(read_subject_fit_texts(folder), source=source)

    def __eq__(self, other) -> bool:
        if not isinstance(other, SubjectFit):
            return NotImplemented
        return self.record == other.record and self.trials.equals(other.trials)

    __hash__ = None  # type: ignore[assignment]  # equal by content, so not hashable

    @property
    def subject(self) -> str:
        return self.record["subject"]

    @property
    def method(self) -> str:
        return self.record["method"]

    @property
    def model(self) -> PLLModel | None:
        """The fitted `PLLModel`, or None when a parameter it needs is undetermined."""
        try:
            return PLLModel.from_dict(self.record, source=f"subject {self.subject}")
        except PllswayInputError:
            return None

    @property
    def warnings(self) -> list:
        """Every warning of the fit (data, identification, adequacy, flags), one line each."""
        return list(self.record.get("warnings") or [])

    @property
    def parameters(self) -> dict:
        """Table I's values of this subject (None: undetermined), by key."""
        return {p.key: self.record.get(p.key) for p in PARAMETERS if p.in_table}

    @property
    def intervals(self) -> dict:
        """Bootstrap intervals ``{key: (lower, upper)}`` (empty without ``replicates``)."""
        ci = self.record.get("ci") or {}
        return {k: (v["lower"], v["upper"]) for k, v in ci.items()
                if isinstance(v, dict) and "lower" in v}

    def to_dict(self) -> dict:
        """The contents of model.json."""
        return json.loads(self.texts[MODEL_FILE])

    def summary(self) -> str:
        """A plain-text summary: every parameter with its unit, basis, interval and flag,
        the adequacy verdict and the warnings."""
        d = self.record
        unit = d.get("platform_unit", "mm")
        lines = [f"Subject {self.subject}: method {self.method}, {d.get('n_locked')} of "
                 f"{d.get('n_trials')} trials locked",
                 f"{'parameter':<14}{'value':>14}  {'unit':<14}{'basis':<8}interval  flag"]
        basis, flagged, ivs = d.get("basis") or {}, d.get("flagged") or {}, self.intervals
        for p in PARAMETERS:
            if not p.in_table:
                continue
            iv = ivs.get(p.key)
            ci = f"[{format_value(iv[0])}, {format_value(iv[1])}]" if iv else ""
            flag = (flagged.get(p.key) or {}).get("kind", "")
            lines.append(f"{p.key:<14}{format_value(d.get(p.key)):>14}  "
                         f"{p.unit.replace('mm', unit) if p.key == 'A_f' else p.unit:<14}"
                         f"{basis.get(p.key) or '':<8}{ci}  {flag}".rstrip())
        lines += [f"interval of {k}: {why}" for k, why in interval_remarks(d).items()]
        ad = d.get("adequacy") or {}
        lines.append(f"adequacy: {format_value(ad.get('verdict'))} ({ad.get('reason', '')}); "
                     f"the verdict tests the shape of the phases (better than chance, better "
                     f"than a linear system), not that the values are right: read the "
                     f"basis, the flags and the intervals for that")
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def summary_frame(self):
        """`summary` as a DataFrame: one row per parameter of Table I (index the key) with
        ``value``, ``unit``, ``basis``, ``lower``, ``upper`` (the interval, NaN without one)
        and ``flag`` (its kind, or "")."""
        import pandas as pd

        d, ivs = self.record, self.intervals
        basis, flagged = d.get("basis") or {}, d.get("flagged") or {}
        unit = d.get("platform_unit", "mm")
        rows = {p.key: {"value": np.nan if d.get(p.key) is None else d[p.key],
                        "unit": p.unit.replace("mm", unit) if p.key == "A_f" else p.unit,
                        "basis": basis.get(p.key) or "",
                        "lower": ivs.get(p.key, (np.nan, np.nan))[0],
                        "upper": ivs.get(p.key, (np.nan, np.nan))[1],
                        "flag": (flagged.get(p.key) or {}).get("kind", "")}
                for p in PARAMETERS if p.in_table}
        return pd.DataFrame.from_dict(rows, orient="index").rename_axis("parameter")

    def __str__(self) -> str:
        return self.summary()

    def __repr__(self) -> str:
        d = self.record
        verdict = (d.get("adequacy") or {}).get("verdict")
        return (f"<SubjectFit {self.subject}: method {self.method}, {d.get('n_locked')} of "
                f"{d.get('n_trials')} trials locked, adequacy {verdict}>")

    def _repr_html_(self) -> str:
        import html

        return f"<pre>{html.escape(self.summary())}</pre>"

    # -- figures (pllsway.app.plotting) -------------------------------------------------

    def plot_phase(self, ax=None):
        """Fig. 5: measured and model phase shift against platform frequency."""
        from .plotting import plot_phase_vs_frequency

        return plot_phase_vs_frequency(self, ax=ax)

    def plot_amplitude(self, ax=None):
        """Fig. 6: measured and model amplitude against platform frequency."""
        from .plotting import plot_amplitude_vs_frequency

        return plot_amplitude_vs_frequency(self, ax=ax)

    def read_data(self) -> SubjectData:
        """The subject's records: those fitted, or read again from `source`."""
        if self.data is not None:
            return self.data
        if self.source is None:
            raise PllswayInputError(f"subject {self.subject}: the cohort folder is not known; "
                                    f"pass data=", parameter="data")
        return read_subject(self.source, **self.read_options)

    def plot_extraction(self, trial=0, *, data: SubjectData | None = None, ax=None):
        """Fig. 1: one trial's CoP and platform with their extracted sinusoids (eq. 5-10).

        Parameters
        ----------
        trial : int or str
            The trial's position or name.
        data : SubjectData, optional
            The subject's records (default: read again from `source`).
        """
        from .plotting import locked_mask, plot_extraction

        data = data or self.read_data()
        names = [t.name for t in data.trials]
        k = names.index(trial) if isinstance(trial, str) and trial in names else trial
        if not isinstance(k, int) or not -len(names) <= k < len(names):
            raise PllswayInputError(f"trial={trial!r} is not one of {names}",
                                    parameter="trial")
        t = data.trials[k]
        band = tuple((self.record.get("options") or {}).get("cop_band_hz", (0.25, 1.2)))
        plat = extract_sinusoid(t.platform, data.fs, band=DEFAULT_PLATFORM_BAND_HZ)
        cop = extract_sinusoid(t.cop, data.fs, band=band)
        row = self.trials[self.trials["trial"].astype(str) == str(t.name)]
        locked = bool(locked_mask(row)[0]) if len(row) else None
        said = {True: "locked", False: "not locked", None: ""}[locked]
        return plot_extraction(
            np.arange(t.cop.size) / data.fs, t.platform, t.cop, plat, cop, ax=ax,
            platform_unit=self.record.get("platform_unit") or "mm",
            title=f"Fig. 1: subject {self.subject}, trial {t.name} at {plat.freq:.3g} Hz"
                  + (f" ({said})" if said else "") + ": extracted sinusoids")

    def capture_map(self, *, n_freqs: int = 41, n_amplitudes: int = 10,
                    duration_s: float = 40.0, progress=None):
        """Where the fitted model locks (`pllsway.model.capture.capture_map`) on a grid that
        holds every trial; draw it with `plot_capture_map(cmap, trials=fit.trials)`.

        Parameters
        ----------
        n_freqs, n_amplitudes : int
            Grid size.
        duration_s : float
            Length of each simulation, s (the second half is the steady state).
        """
        from ..model.capture import capture_grid, capture_map

        model = self.model
        if model is None:
            raise PllswayInputError(f"subject {self.subject}: no model (a parameter is "
                                    f"undetermined), so no capture map", parameter="model")
        amp = next(c for c in self.trials.columns if c.startswith("A_platform_"))
        F, A = capture_grid(model.f_q_hz, trial_freqs=self.trials["f_platform_hz"],
                            trial_amplitudes=self.trials[amp], n_freqs=n_freqs,
                            n_amplitudes=n_amplitudes)
        return capture_map(model, F, A, fs=float(self.record["fs_hz"]),
                           duration_s=duration_s, progress=progress)

    def simulate_trials(self, *, data: SubjectData | None = None) -> list:
        """The fitted model driven by each fitted trial's platform record, noise-free:
        ``[(trial name, platform frequency in Hz, SimulationResult)]`` ([] without a model).

        Parameters
        ----------
        data : SubjectData, optional
            The subject's records (default: read again from `source`).
        """
        model = self.model
        if model is None:
            return []
        data = data or self.read_data()
        f_by_trial = dict(zip(self.trials["trial"].astype(str), self.trials["f_platform_hz"]))
        return [(t.name, float(f_by_trial[str(t.name)]),
                 model.simulate(t.platform - t.platform.mean(), data.fs))
                for t in data.trials if str(t.name) in f_by_trial]

    def plot_frequency(self, *, simulations=None, data: SubjectData | None = None, ax=None):
        """Fig. 3: the model's smoothed frequency F(t) on each trial's platform record.

        Parameters
        ----------
        simulations : list, optional
            `simulate_trials` output, when already at hand.
        """
        from .figstyle import empty_panel, new_axes
        from .plotting import plot_smoothed_frequency

        title = f"Fig. 3: smoothed PLL frequency: subject {self.subject}"
        if self.model is None:
            return empty_panel(new_axes(ax)[1], title,
                               "no model: a parameter it needs is undetermined")
        sims = self.simulate_trials(data=data) if simulations is None else simulations
        return plot_smoothed_frequency([(f, r) for _, f, r in sims], ax=ax, title=title)


@dataclass(frozen=True, eq=False)
class CohortFit:
    """A cohort's fit: Table I, every trial, every subject's fit, failures and warnings.

    Attributes
    ----------
    subjects : dict
        `SubjectFit` by subject id, in the table's order.
    table_text : str
        The text of table.csv.
    failures : list of dict
        Subjects that could not be fitted: ``{"subject", "kind", "error"}`` (kind "input"
        or "internal").
    cohort : Path or None
        The cohort folder, when the fit came from one.
    resumed : list of str
        Subjects taken from an earlier run (``resume=True``).
    run : dict
        The run's provenance (pllsway-run.json: version, command, times, options, workers,
        bootstrap seconds per subject); empty for a fit made in memory.
    pool : str or None
        "condition" or "group" when the fit writes population.csv (`population`).
    notes : list of str
        What the fit could not do beyond its subjects (a population.csv not written).

    Two fits are equal when their files are (provenance aside).
    """

    subjects: dict
    table_text: str = field(repr=False)
    failures: list = field(default_factory=list)
    cohort: Path | None = None
    resumed: list = field(default_factory=list)
    run: dict = field(default_factory=dict, repr=False)
    pool: str | None = None
    notes: list = field(default_factory=list, repr=False)

    def __eq__(self, other) -> bool:
        if not isinstance(other, CohortFit):
            return NotImplemented
        return (self.subjects == other.subjects and self.failures == other.failures
                and self._full_table.equals(other._full_table))

    __hash__ = None  # type: ignore[assignment]  # equal by content, so not hashable

    @classmethod
    def from_subjects(cls, subject_fits: list, failures: Iterable = (), cohort=None,
                      resumed=(), pool: str | None = None) -> "CohortFit":
        """The cohort's fit of its subjects' fits: Table I with its summary rows built from
        their model.json (`pllsway.study.table`)."""
        check_table_subjects(f.subject for f in subject_fits)
        rows = table_with_summary([table_row(f.record) for f in subject_fits])
        return cls(subjects={f.subject: f for f in subject_fits}, table_text=table_text(rows),
                   failures=list(failures), cohort=cohort, resumed=list(resumed), pool=pool)

    def with_cohort(self, cohort) -> "CohortFit":
        """This fit with its subjects' records read from `cohort` (a cohort folder), for the
        figures that need them (`SubjectFit.plot_extraction`)."""
        cohort = Path(cohort)
        if not cohort.is_dir():
            raise PllswayInputError("not a folder", source=cohort)
        subjects = {sid: replace(f, source=cohort / sid if (cohort / sid).is_dir() else None,
                                 data=None)
                    for sid, f in self.subjects.items()}
        return replace(self, subjects=subjects, cohort=cohort)

    @property
    def _full_table(self):
        return parse_table(self.table_text)

    @property
    def table(self):
        """Table I as a DataFrame, safe to average: `to_frame` with flagged values masked.

        ``fit.table["tau_d_s"].mean()`` is Table I's mean row (of a cohort in one condition
        and group; else ``fit.table.groupby("condition")``); ``fit.to_frame(flagged=
        "keep")`` has the values as fitted.
        """
        return self.to_frame()

    def to_frame(self, *, flagged: str = "mask"):
        """Table I as a DataFrame: one row per subject (index ``subject``), the parameters
        (A_f in rad/s per mm, or per deg for a tilting platform: model.json's A_f_unit),
        the marks, the adequacy verdict, then the interval columns.

        Parameters
        ----------
        flagged : {"mask", "keep"}, optional
            "mask" (default): a flagged value (model.json's ``flagged``: on a bound, trading
            off, out of range, or of a model not kept by its adequacy verdict) and its
            interval are NaN, so a mean over a column is Table I's mean row; "keep": the
            values as fitted.

        Returns
        -------
        pandas.DataFrame
            The value columns; ``flagged`` and ``design_determined`` as lists of keys;
            ``adequate`` a nullable boolean (True adequate, False inadequate, <NA>
            indistinguishable or undetermined); ``adequacy`` the verdict itself.
        """
        if flagged not in ("mask", "keep"):
            raise PllswayInputError(f"{flagged=} must be 'mask' or 'keep'",
                                    parameter="flagged")
        import pandas as pd

        df = self._full_table
        df = df[~df["subject"].isin(SUMMARY_ROWS)].set_index("subject")
        for col in ("flagged", "design_determined"):
            df[col] = [str(v).split() if isinstance(v, str) else [] for v in df[col]]
        df["adequate"] = pd.array([{"yes": True, "no": False}.get(v) for v in df["adequate"]],
                                  dtype="boolean")
        df["adequacy"] = [(self.subjects[sid].record.get("adequacy") or {}).get("verdict")
                          if sid in self.subjects else None for sid in df.index]
        if flagged == "mask":
            for sid, keys in df["flagged"].items():
                cols = [c for k in keys for c in (k, f"{k}_lo", f"{k}_hi") if c in df]
                df.loc[sid, cols] = np.nan
        return df

    def summary(self) -> str:
        """Table I as ``pllsway fit`` prints it (marks, mean, std and n rows, footnotes),
        then how many subjects warn: a string, as `SubjectFit.summary` (`summary_frame`
        has the summary rows as a DataFrame)."""
        return "\n".join([self.format_table(), *self.warning_summary()])

    def summary_frame(self):
        """Table I's mean, std and n rows as a DataFrame (flagged and undetermined values
        left out: the mean row is the mean of `table`'s column)."""
        df = self._full_table
        return df[df["subject"].isin(SUMMARY_ROWS)].set_index("subject")

    @property
    def trials(self):
        """Every trial of every subject: one DataFrame, a ``subject`` column first."""
        import pandas as pd

        frames = [f.trials.assign(subject=s)[["subject", *f.trials.columns]]
                  for s, f in self.subjects.items()]
        return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()

    def compare(self, by: str = "condition", *, levels=None, paired=None,
                trials: str = "all", covariate: str | None = None, seed: int = 0,
                mixed: bool = False):
        """Compare two conditions or groups at every platform frequency: the gain, the phase
        and the complex response, with permutation p-values and the 95 % intervals that
        invert them (docs/statistics.md; `pllsway.study.compare`).

        Parameters
        ----------
        by : {"condition", "group"}
            What the levels are (subject.toml's condition; subject.toml's or the
            participants table's group).
        levels : (str, str), optional
            (a, b): b is compared against a (default: the two levels there are, sorted).
        paired : bool, optional
            Default: paired when participants have both levels (conditions), else unpaired.
        trials : {"all", "locked"}
            Which trials (default all: an unlocked trial's response is a response too).
        covariate : str, optional
            A participants-table column: its correlation with gain and phase, per level and
            frequency, is added (rows with ``covariate`` set).
        seed : int
            Seed of random permutations (and of a covariate's bootstrap).
        mixed : bool
            Estimate the level effects from a linear mixed model (gain and phase against
            frequency x level, a random intercept per participant; Wald intervals and
            p-values) instead (`pllsway.study.mixed`).

        Returns
        -------
        pandas.DataFrame
            comparisons.csv's rows (`pllsway.study.compare.COMPARISON_COLUMNS`, then
            unit, the trials used per level, which trials, the covariate); ``.attrs`` holds
            by, levels, paired, trials and the notes (what was left out).
        """
        from .comparisons import compare_fit

        result = compare_fit(self, by=by, levels=levels, paired=paired, trials=trials,
                             covariate=covariate, seed=seed, mixed=mixed)
        table = result.table.copy()
        table.attrs.update({k: v for k, v in result.to_dict().items() if k != "rows"})
        return table

    def share(self, share=("tau_d_s", "f_q_hz"), *, replicates: int | None = None,
              seed: int = 0, levels=None, progress=None):
        """Fit each participant's conditions together with the parameters `share` shared,
        and test each shared parameter for a difference between the conditions
        (`pllsway.fit.shared`: a parametric-bootstrap likelihood-ratio test).

        Parameters
        ----------
        share : sequence of str
            Some of tau_d_s, f_q_hz, A_f.
        replicates : int, optional
            Bootstrap replicates a participant (default
            `pllsway.fit.shared.DEFAULT_SHARED_REPLICATES`; 0: estimates only).
        seed : int
            Seed of the replicates.
        levels : sequence of str, optional
            The conditions fitted together (default: all of a participant's).
        progress : callable, optional
            ``progress(participant)`` returns a wrapper of the replicates' range.

        Returns
        -------
        pandas.DataFrame
            shared.csv's rows (`pllsway.app.shared_table.SHARED_TABLE_COLUMNS`);
            ``.attrs["notes"]`` says who was left out.
        """
        from ..fit.shared import DEFAULT_SHARED_REPLICATES
        from .shared_table import shared_table

        return shared_table(self, share, seed=seed, levels=levels, progress=progress,
                            replicates=DEFAULT_SHARED_REPLICATES if replicates is None
                            else replicates)

    def population(self, by: str | None = None, *, estimator: str = "two-stage"):
        """Population values of tau_d, F_q and A_f per condition or group (`by`; None:
        the whole cohort as one), with their 95 % intervals and the between-subject sd:
        population.csv's rows, a DataFrame.

        Parameters
        ----------
        by : {"condition", "group"}, optional
        estimator : {"two-stage", "hierarchical"}
            "two-stage": the random-effects mean over the subjects whose own fit
            determines each value, null where fewer than three do
            (`pllsway.study.population`). "hierarchical": one model of every subject's
            locked trials together, each subject's PLL drawn from the population's
            (`pllsway.study.hierarchical`): it can determine the population where no
            subject determines its own, and is null where the pooled trials do not
            either. It reads the trials again from the cohort folder.
        """
        if estimator == "hierarchical":
            from .population_fit import hierarchical_population_table

            return hierarchical_population_table(self, by)
        if estimator != "two-stage":
            raise PllswayInputError(f"estimator={estimator!r} must be 'two-stage' or "
                                    f"'hierarchical'", parameter="estimator")
        from .comparisons import population_table

        return population_table({s: f.record for s, f in self.subjects.items()}, by)

    def responses(self, by: str = "condition", *, trials: str = "all"):
        """Each level's gain (geometric mean over participants) and phase (circular mean,
        deg) per platform frequency, with Student's 95 % intervals over participants: a
        DataFrame (`pllsway.study.compare.level_responses`)."""
        from .comparisons import level_table

        return level_table(self, by=by, trials=trials)

    def plot_responses(self, by: str = "condition", *, trials: str = "all", ax=None):
        """Gain and phase per frequency and level with their intervals (`responses`): the
        figure a paper prints. `ax`: two Axes (gain, phase), or None."""
        from .plot_cohort import plot_level_responses

        table = self.responses(by, trials=trials)  # refuses subjects of two platform units
        amp = [c for c in self.trials.columns if c.startswith("A_platform_")]
        unit = amp[0].removeprefix("A_platform_") if len(amp) == 1 else None
        return plot_level_responses(table, by=by, unit=unit, ax=ax)

    @property
    def warnings(self) -> dict:
        """Each subject's warnings, by id (subjects without one left out)."""
        return {s: f.warnings for s, f in self.subjects.items() if f.warnings}

    def warning_summary(self, where: str = "model.json") -> list:
        """A few lines: how many subjects warn, of which kinds, and where to read them."""
        return warning_summary({s: warning_counts(f.record) for s, f in self.subjects.items()},
                               where)

    def format_table(self) -> str:
        """Table I as text, with marks and footnotes (as ``pllsway fit`` prints it)."""
        return format_table(with_verdicts(self._full_table.to_dict("records"),
                                          {s: f.record for s, f in self.subjects.items()}))

    def __str__(self) -> str:
        return self.format_table()

    def __repr__(self) -> str:
        ids = list(self.subjects)
        shown = ", ".join(ids[:6]) + (", ..." if len(ids) > 6 else "")
        failed = f", {len(self.failures)} failed" if self.failures else ""
        where = f", cohort {str(self.cohort)!r}" if self.cohort is not None else ""
        return f"<CohortFit: {len(ids)} subjects ({shown}){failed}{where}>"

    def _repr_html_(self) -> str:
        import html

        return f"<pre>{html.escape(self.format_table())}</pre>"

    def save(self, out, *, force: bool = False) -> Path:
        """Write the fit into `out`: exactly the files ``pllsway fit`` writes.

        Parameters
        ----------
        out : path-like
            Output folder; refused when it holds files pllsway did not write, unless
            `force`.
        """
        out = Path(out)
        if not self.subjects:
            raise PllswayInputError("the fit has no subject to save", parameter="out")
        check_fit_output(out, self.cohort, force=force)
        out = prepare_output_dir(out, force=True)
        with output_lock(out):
            self._write(out)
        return out

    def _write(self, out: Path) -> None:
        """Write the files (`save`, holding the lock on `out`)."""
        clear_fit_outputs(out)
        for sid, f in self.subjects.items():
            write_fit_texts(out / sid, f.texts)
        write_fit_texts(out, {TABLE_FILE: self.table_text})
        if self.pool is not None:
            from .comparisons import population_csv_text

            write_fit_texts(out, {POPULATION_FILE: population_csv_text(
                self.population(self.pool))})
        errors = out / ERRORS_FILE
        if self.failures:
            write_fit_texts(out, {ERRORS_FILE: csv_text(self.failures,
                                                        ("subject", "kind", "error"))})
        elif errors.exists():
            errors.unlink()
        first = next(iter(self.subjects.values()))
        write_run_marker(out, "fit", **cohort_fields(self.cohort, out),
                         options=first.record.get("options"), status="finished",
                         subjects=list(self.subjects), pool=self.pool,
                         failed=[f["subject"] for f in self.failures])


def read_fit(out) -> CohortFit:
    """Read the output folder of ``pllsway fit`` (or of `CohortFit.save`) back.

    Parameters
    ----------
    out : path-like
        The folder: table.csv, one folder per subject, errors.csv when some failed.

    Returns
    -------
    CohortFit
        Equal to the fit that wrote the folder; its subjects know their cohort folder
        when the run marker names one that exists (for `SubjectFit.plot_extraction`).
    """
    folder = read_fit_folder(out)
    cohort = folder.cohort
    subjects = {}
    for sid in folder.subjects:
        src = cohort / sid if cohort is not None and (cohort / sid).is_dir() else None
        subjects[sid] = replace(SubjectFit.read(folder.path / sid, source=src),
                                read_options=folder.read_options)
    _check_table_agrees(folder, subjects)
    pool = folder.run.get("pool") if isinstance(folder.run, dict) else None
    return CohortFit(subjects=subjects, table_text=folder.table_text,
                     failures=folder.failures, cohort=cohort, run=folder.run,
                     pool=pool if pool in ("condition", "group") else None)


def _check_table_agrees(folder, subjects: dict) -> None:
    """table.csv's values are its subjects' model.json values (10 significant digits): a
    table edited by hand was shown in the report as if it were the fit."""
    table = parse_table(folder.table_text)
    table = table.set_index(table["subject"].map(unquoted))
    for sid, f in subjects.items():
        for col, want in table_row(f.record).items():
            if col == "subject" or col not in table.columns or not isinstance(
                    want, (int, float)) or isinstance(want, bool):
                continue
            got = float(table.loc[sid, col])
            if not (np.isnan(got) and np.isnan(want) or np.isclose(got, want, rtol=1e-9,
                                                                    atol=0)):
                raise PllswayInputError(
                    f"{col} of subject {sid} is {got:g} here but {want:g} in its model.json "
                    f"(edited by hand?); rerun pllsway fit, or restore the file",
                    source=folder.path / TABLE_FILE, field=col)
