"""What a user waits for: one subject's fit, its bootstrap, a report, the demo, BLAS under
a competing load, one simulation against the loop-then-filter baseline, memory.

Each case prints a row of the benchmark table (baseline, pllsway, ratio) and adds its
target to `TARGETS`, which `python -m benchmarks` prints at the end with a status. The
targets are those of the speed issue; absolute times are only indicative on shared
machines, so each case also gives a ratio against a baseline timed in the same run.
"""

from __future__ import annotations

import math
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
import tracemalloc
from pathlib import Path

import numpy as np

FS = 100.0
#: (target, measured text, ratio text, met?) of every case run.
TARGETS: list = []


def work_unit(repeat: int = 21) -> float:
    """W, the unit of the cohort-scale targets, s: ten numpy rfft and ten numpy cos of
    12000 samples, the median of `repeat` runs (timed again wherever a target is given in
    W, so that a target's ratio does not move with the machine's speed)."""
    y = np.random.default_rng(0).normal(size=12000)

    def work():
        for _ in range(10):
            np.fft.rfft(y)
            np.cos(y)

    work()
    return _median(work, repeat)


def target(name: str, measured: str, ratio: str, met: bool | None) -> None:
    """Record a target's outcome (met None: stated, not a pass/fail target)."""
    TARGETS.append((name, measured, ratio, met))


def print_targets() -> None:
    """The targets table: each target, what was measured, its ratio and its status."""
    print("\n| target | measured | ratio | status |\n|---|---|---|---|")
    for name, measured, ratio, met in TARGETS:
        status = "stated" if met is None else ("met" if met else "NOT met")
        print(f"| {name} | {measured} | {ratio} | {status} |", flush=True)


def _row(case, base_s, ours_s, size, note=""):
    ratio = base_s / ours_s if ours_s > 0 else math.inf
    print(f"| {case} | {base_s * 1e3:,.1f} ms | {ours_s * 1e3:,.2f} ms | {ratio:,.1f}x | "
          f"{size} | {note} |", flush=True)
    return ratio


def _median(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def demo_subject(index: int = 0):
    """Demo subject S(index+1), synthesized as `pllsway demo` does (4 trials of 120 s)."""
    from pllsway.io.spec_table import demo_spec_path, read_spec_table
    from pllsway.study.synth import synthesize_subject

    spec = read_spec_table(demo_spec_path())[index]
    return synthesize_subject(spec, FS, seed=[7, index])[0]


# ----------------------------------------------------------------- one subject

def bench_subject_fit(repeat: int) -> float:
    """Method paper, nls with eq. 15 alone, and nls with the fit by simulation (the
    full-model fit, on by default) on demo S1, against one extraction of a 120 s trial (the
    unit of work the fit repeats); returns the paper fit's time, s."""
    from pllsway import extract_sinusoid
    from pllsway.fit.nls import NLSOptions
    from pllsway.fit.subject import FitOptions, estimate_subject

    data = demo_subject()
    cop = data.trials[0].cop
    extract_sinusoid(cop, FS, band=(0.25, 1.2))
    unit = _median(lambda: extract_sinusoid(cop, FS, band=(0.25, 1.2)), repeat)
    options = {"paper": FitOptions(method="paper"),
               "eq15": FitOptions(method="nls", nls=NLSOptions(refine=False)),
               "full": FitOptions(method="nls")}
    times = {}
    for name, opts in options.items():
        estimate_subject(data, opts)  # compile and cache outside the timing
        times[name] = _median(lambda o=opts: estimate_subject(data, o), max(3, repeat // 3))
    paper, extra, full = times["paper"], times["eq15"] - times["paper"], times["full"]
    for case, t, note in (("one subject, method paper (demo S1, 4 trials)", paper, ""),
                          ("one subject, method nls (eq. 15), beyond paper", extra,
                           f"; nls (eq. 15) {times['eq15'] * 1e3:.0f} ms in all"),
                          ("one subject, method nls with the fit by simulation", full, "")):
        print(f"| {case} | {unit * 1e3:,.1f} ms | {t * 1e3:,.1f} ms | {t / unit:,.0f} "
              f"extractions | 4 x 12000 samples | baseline: one CoP extraction{note} |",
              flush=True)
    target("one subject, method paper <= 50 ms", f"{paper * 1e3:.0f} ms",
           f"{paper / unit:.0f} extractions", paper <= 0.050)
    target("method nls (eq. 15) <= 30 ms beyond paper", f"{extra * 1e3:.0f} ms",
           f"{extra / unit:.0f} extractions", extra <= 0.030)
    target("full-model fit (nls, fit by simulation) <= 1 s", f"{full * 1e3:.0f} ms",
           f"{full / unit:.0f} extractions", full <= 1.0)
    return paper


#: Demo subject of the bootstrap case: S2, whose eq.-15 fit determines g (S1's does not, and
#: a fit without g has no bootstrap)
BOOTSTRAP_SUBJECT = 1


def _bootstrap_cost(opts_point, opts, replicates: int):
    """(point fit, per replicate) of demo S2, s, one core."""
    from pllsway.fit.pipeline import estimate_with_intervals
    from pllsway.fit.subject import estimate_subject

    data = demo_subject(BOOTSTRAP_SUBJECT)
    estimate_subject(data, opts_point)
    point = _median(lambda: estimate_subject(data, opts_point), 3)
    t0 = time.perf_counter()
    estimate_with_intervals(data, opts)
    return point, (time.perf_counter() - t0 - point) / replicates


def bench_bootstrap(replicates: int) -> None:
    """`replicates` replicates of demo S2, one core, scaled to 200: with the eq.-15 fit and
    with the full-model fit (the default, whose target is 3125 W)."""
    from pllsway.fit.nls import NLSOptions
    from pllsway.fit.subject import FitOptions

    for label, nls in (("eq. 15", NLSOptions(refine=False)), ("full model", NLSOptions())):
        point, per = _bootstrap_cost(FitOptions(method="nls", nls=nls),
                                     FitOptions(method="nls", nls=nls, replicates=replicates,
                                                seed=1), replicates)
        at_200 = point + 200 * per
        _row(f"bootstrap, method nls ({label}), {replicates} replicates (demo S2)", point,
             per, "4 trials", f"baseline: the point fit; per replicate {per * 1e3:.0f} ms; "
                              f"R = 200 takes {at_200:.1f} s (scaled)")
        if label == "eq. 15":
            target("bootstrap R = 200 of one subject <= 5 s (one core, eq. 15)",
                   f"{at_200:.1f} s (scaled from R = {replicates})",
                   f"{per / point:.2f} point fits a replicate", at_200 <= 5.0)
        else:
            unit = work_unit()
            target("bootstrap R = 200 of one subject, full model (the default) <= 3125 W",
                   f"{at_200:.1f} s, {per * 1e3:.0f} ms a replicate (scaled from R = "
                   f"{replicates})", f"{at_200 / unit:,.0f} W (W = {unit * 1e3:.2f} ms)",
                   at_200 / unit <= 3125)


# ----------------------------------------------------------------- report, demo, --jobs

def _demo_fit(root: Path) -> Path:
    """The demo cohort synthesized and fitted into `root` (once per run)."""
    from pllsway.app.run import run_cohort
    from pllsway.fit.subject import FitOptions
    from pllsway.io.cohort_folder import write_subject
    from pllsway.io.spec_table import demo_spec_path, read_spec_table
    from pllsway.study.synth import synthesize_subject

    if not (root / "fit" / "table.csv").exists():
        shutil.rmtree(root, ignore_errors=True)
        for i, spec in enumerate(read_spec_table(demo_spec_path())):
            write_subject(root / "cohort" / spec.subject,
                          synthesize_subject(spec, FS, seed=[7, i])[0])
        run_cohort(root / "cohort", root / "fit", FitOptions(), jobs=1)
    return root


def _cohort_of(root: Path, n: int) -> Path:
    """A cohort of `n` subjects, the demo's nine copied in turn (made once per run)."""
    folder = root / f"cohort-{n}"
    if not folder.exists():
        demo = sorted((root / "cohort").iterdir())
        for i in range(n):
            shutil.copytree(demo[i % len(demo)], folder / f"C{i:03d}")
    return folder


def bench_jobs(root: Path) -> None:
    """A cohort's fit with the default --jobs against --jobs 1: the demo's nine subjects,
    one of them, and 100 (the nine copied)."""
    from pllsway.app.run import run_cohort
    from pllsway.fit.subject import FitOptions

    for n in (9, 1, 100):
        cohort = root / "cohort" if n == 9 else _cohort_of(root, n)
        times: dict = {1: [], None: []}
        for _ in range(3 if n < 100 else 2):  # in turn, the fastest: short runs vary by 10 %
            for jobs in (1, None):
                out = root / f"fit-{n}-jobs-{jobs}"
                shutil.rmtree(out, ignore_errors=True)
                t0 = time.perf_counter()
                run_cohort(cohort, out, FitOptions(), jobs=jobs)
                times[jobs].append(time.perf_counter() - t0)
        base, ours = min(times[1]), min(times[None])
        ratio = _row(f"cohort fit of {n} subject(s), default --jobs", base, ours,
                     f"{n} subjects", "baseline: --jobs 1")
        target(f"default --jobs never slower than --jobs 1 ({n} subject(s)) <= 1.1x",
               f"{ours:.2f} s against {base:.2f} s", f"{1 / ratio:.2f}x the time",
               ours <= 1.1 * base)


def bench_report(root: Path) -> None:
    """`build_report` on the demo fit as users get it, against every format drawn in one
    process (what a report did before figures were drawn once)."""
    import matplotlib

    matplotlib.use("Agg")
    from pllsway.app.report import build_report

    fit = root / "fit"
    t0 = time.perf_counter()
    build_report(fit, formats=("png", "svg", "pdf"), jobs=1)
    base = time.perf_counter() - t0
    t0 = time.perf_counter()
    build_report(fit)
    ours = time.perf_counter() - t0
    t0 = time.perf_counter()
    build_report(fit, formats=())
    bare = time.perf_counter() - t0
    ratio = _row("report of the demo fit (9 subjects, 51 figures)", base, ours, "51 figures",
                 f"baseline: PNG, SVG and PDF in one process; --formats none {bare:.1f} s")
    cpu = _report_cpu(fit)
    target("the report's CPU a subject (default settings) <= 0.5 s", f"{cpu:.2f} s a subject "
           f"(9 subjects, every process)", f"{cpu / 0.5:.1f}x the target", cpu <= 0.5)
    target("pllsway report on the demo <= 3 s", f"{ours:.1f} s (PNG); {bare:.1f} s "
           f"(--formats none)", f"{ratio:.1f}x every format", ours <= 3.0)


def _report_cpu(fit: Path) -> float:
    """CPU seconds a subject of `pllsway report` at its default settings, this process and
    its workers together, in a fresh process."""
    code = ("import resource, sys; from pllsway.app.report import build_report; "
            "build_report(sys.argv[1]); "
            "s = resource.getrusage(resource.RUSAGE_SELF); "
            "c = resource.getrusage(resource.RUSAGE_CHILDREN); "
            "print(s.ru_utime + s.ru_stime + c.ru_utime + c.ru_stime)")
    out = subprocess.run([sys.executable, "-c", code, str(fit)], check=True,
                         capture_output=True, text=True, env={**os.environ, "MPLBACKEND": "Agg"})
    n = sum(1 for p in fit.iterdir() if (p / "model.json").exists())
    return float(out.stdout.split()[-1]) / max(n, 1)


def bench_demo() -> None:
    """`pllsway demo` end to end in a fresh process, against the interpreter's start with
    numpy and click; its target is 5000 W."""
    out = Path(tempfile.mkdtemp(prefix="pllsway-bench-demo-"))
    try:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-c", "import numpy, click"], check=True)
        base = time.perf_counter() - t0
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "pllsway.cli", "demo", "--out", str(out / "d")],
                       check=True, capture_output=True)
        ours = time.perf_counter() - t0
    finally:
        shutil.rmtree(out, ignore_errors=True)
    print(f"| pllsway demo, end to end (fresh process) | {base * 1e3:,.0f} ms | "
          f"{ours * 1e3:,.0f} ms | {ours / base:,.0f}x the baseline's time | 9 subjects | "
          f"baseline: python -c 'import numpy, click' |", flush=True)
    unit = work_unit()
    target("pllsway demo <= 5000 W end to end", f"{ours:.1f} s ({ours / base:.0f}x an "
           f"interpreter's start)", f"{ours / unit:,.0f} W (W = {unit * 1e3:.2f} ms)",
           ours / unit <= 5000)


# ----------------------------------------------------------------- BLAS under load

def bench_blas_under_load(calls: int) -> None:
    """extract_sinusoid with two busy processes beside it: as the library runs it (one BLAS
    thread) against the same computation with BLAS allowed two threads. Mean times: a
    thread that waits for a busy core shows in the mean, not the median."""
    from threadpoolctl import threadpool_limits

    from pllsway import extract_sinusoid

    rng = np.random.default_rng(4)
    y = np.cos(2 * np.pi * 0.61 * np.arange(12000) / FS) + rng.normal(0, 1, 12000)
    threaded = extract_sinusoid.__wrapped__  # the computation without its thread limit

    def mean_time(fn):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        return (time.perf_counter() - t0) / calls

    ours = lambda: extract_sinusoid(y, FS, band=(0.25, 1.2))  # noqa: E731
    # a control without BLAS of about the same length: how much the load slows any work
    control = lambda: [np.cumsum(np.sqrt(np.abs(y)) * 1.0001) for _ in range(40)]  # noqa: E731
    def rounds():  # ours and the control in turn, so that both see the same load
        pairs = [(mean_time(ours), mean_time(control)) for _ in range(5)]
        return tuple(statistics.mean(x) for x in zip(*pairs))

    ours()
    quiet, quiet_control = rounds()
    busy = [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]
    try:
        time.sleep(0.3)
        loaded, loaded_control = rounds()
        with threadpool_limits(limits=2, user_api="blas"):
            base = mean_time(lambda: threaded(y, FS, band=(0.25, 1.2)))
    finally:
        for p in busy:
            p.kill()
    slowdown, share = loaded / quiet, loaded_control / quiet_control
    ratio = _row("extraction under a competing load (2 busy processes, mean)", base, loaded,
                 f"{calls} calls", f"baseline: two BLAS threads; ours unloaded "
                                   f"{quiet * 1e3:.2f} ms; the load slows ours {slowdown:.1f}x "
                                   f"and a computation without BLAS {share:.1f}x")
    # immune: the load slows the library no more than it slows work that uses no BLAS
    # (three runnable processes on two cores), with 50 % for the scheduler's noise (single
    # runs of 100 calls gave 1.3x-2.1x for the same code)
    target("library calls immune to BLAS threading under load", f"slowed {slowdown:.1f}x "
           f"by the load (work without BLAS: {share:.1f}x)", f"{ratio:.1f}x two threads",
           slowdown <= 1.5 * share)


# ----------------------------------------------------------------- one simulation

def loop_then_sosfilt_pll(model, u, fs):
    """The issue's baseline: a Python loop over samples for the delay, the phase detector,
    the loop filter and the oscillator, then scipy.signal.sosfilt for the two 0.1 Hz
    filters (x_F of omega, started in its steady state at omega_q; x_A of the rectified
    delayed platform) and the output of eq. 24."""
    from scipy.signal import sosfilt, sosfilt_zi

    from pllsway.model.pll import smoothing_filter

    n = len(u)
    T = 1.0 / fs
    w_q = 2 * math.pi * model.f_q_hz
    D = model.tau_d_s * fs
    c1 = model.tau_f_s / (model.tau_f_s + T)
    c2 = T * model.A_f / (model.tau_f_s + T)
    ph = model.phi_q_rad - w_q * T
    xp = math.cos(ph)
    xf, om = 0.0, w_q
    omega, x_p, u_abs = [0.0] * n, [0.0] * n, [0.0] * n
    for k in range(n):
        pos = min(max(k - D, 0.0), n - 1.0)
        k0 = int(math.floor(pos))
        fr = pos - k0
        ud = (1 - fr) * u[k0] + fr * u[min(k0 + 1, n - 1)]
        base = ph + 0.5 * T * (om + w_q + c1 * xf)
        beta = 0.5 * T * c2 * ud
        p = base + beta * xp
        for _ in range(6):
            dn = -(p - base - beta * math.cos(p)) / (1 + beta * math.sin(p))
            p += dn
            if abs(beta) * dn * dn <= 2e-12:
                break
        xp = math.cos(p)
        xf = c1 * xf + c2 * ud * xp
        om = w_q + xf
        ph = p
        omega[k], x_p[k], u_abs[k] = om, xp, 0.5 * math.pi * abs(ud)
    sos = smoothing_filter(fs)
    x_F = sosfilt(sos, omega, zi=sosfilt_zi(sos) * w_q)[0]
    x_A = sosfilt(sos, u_abs)
    g1, g2, g3 = model.g
    dw = x_F - w_q
    return (model.A_q_mm + g1 * x_A + g2 * dw + g3 * x_A * dw) * np.asarray(x_p)


def bench_one_simulation(model, repeat: int, check) -> None:
    n = 12000
    u = 1.2 * np.sin(2 * np.pi * 0.55 * np.arange(n) / FS)
    model.simulate(u[:100], FS)
    ref = loop_then_sosfilt_pll(model, u.tolist(), FS)
    # the median of 5 runs: one run of a 25 ms Python loop moved the ratio by 10 % between
    # runs on a shared machine (the first also pays scipy.signal's first call)
    base = _median(lambda: loop_then_sosfilt_pll(model, u.tolist(), FS), 5)
    ours = _median(lambda: model.simulate(u, FS), repeat)
    cop = model.simulate(u, FS).cop
    check(np.allclose(cop, ref, rtol=1e-9, atol=1e-9),
          f"simulation (loop then sosfilt): max |diff| {np.max(np.abs(cop - ref)):.3g} mm")
    ratio = _row("PLL simulation, against a loop then sosfilt", base, ours, f"N = {n}",
                 "baseline: the loop for delay, detector, loop filter, oscillator; "
                 "scipy.signal.sosfilt for the two filters")
    target("one simulation >= 40x the loop-then-sosfilt baseline", f"{ours * 1e3:.2f} ms",
           f"{ratio:.0f}x", ratio >= 40)


# ----------------------------------------------------------------- memory

def bench_memory(model) -> None:
    """Peak memory (tracemalloc, numpy arrays included) of a capture map and of a
    bootstrap, against the size of one record."""
    from pllsway.fit.pipeline import estimate_with_intervals
    from pllsway.fit.subject import FitOptions
    from pllsway.model.capture import capture_map

    record = 4000 * 8  # one 40 s simulation at 100 Hz, float64
    F, A = np.linspace(0.3, 1.0, 41), np.linspace(0.2, 2.0, 10)
    block = 100
    tracemalloc.start()
    capture_map(model, F, A, duration_s=40.0, block=block)
    _, peak_map = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    data = demo_subject()
    tracemalloc.start()
    estimate_with_intervals(data, FitOptions(method="nls", replicates=10, seed=2))
    _, peak_boot = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    per_case = peak_map / (block * record)
    print(f"| memory: capture map 41 x 10, block {block} | | {peak_map / 1e6:.0f} MB | "
          f"{per_case:.1f} records a case | {block} x 4000 samples a block | bootstrap of "
          f"demo S1 (R = 10): {peak_boot / 1e6:.0f} MB, "
          f"{peak_boot / (12000 * 8 * 4):.0f} trial records of its 4 |", flush=True)
    target("capture map and bootstrap hold O(batch x record)", f"map {peak_map / 1e6:.0f} MB "
           f"(block {block}); bootstrap {peak_boot / 1e6:.0f} MB", f"{per_case:.1f} records "
           f"a case", None)


def interactive_cases(repeat: int, quick: bool, model, check) -> None:
    """Every case of this module, in the order of the issue's targets."""
    bench_subject_fit(repeat)
    bench_bootstrap(10 if quick else 40)
    bench_one_simulation(model, repeat, check)
    bench_blas_under_load(10 if quick else 20)
    root = Path(os.environ.get("PLLSWAY_BENCH_CACHE",
                               Path(tempfile.gettempdir()) / "pllsway-bench")) / "demo"
    _demo_fit(root)
    bench_jobs(root)
    bench_report(root)
    bench_demo()
    bench_memory(model)
