"""Benchmarks of pllsway against plainly written baselines, timed in the same run.

    python -m benchmarks [--subjects 1000] [--quick]      (or: make bench)

Each case prints the baseline's time, ours, the ratio and the problem size. The baselines
are written out here, literally, not imported from the package. The runner exits non-zero
only when a result disagrees with its baseline, never because of a time.
"""

from __future__ import annotations

import argparse
import math
import os
import platform
import resource
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pllsway import PLLModel, extract_sinusoid
from pllsway.model.pll import simulate_batch, smoothing_filter

from .interactive import interactive_cases, print_targets, target

FS = 100.0
FAILURES: list[str] = []


def timed(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), out


def report(case, base_s, ours_s, size, note=""):
    ratio = base_s / ours_s if ours_s > 0 else math.inf
    print(f"| {case} | {base_s * 1e3:,.1f} ms | {ours_s * 1e3:,.2f} ms | {ratio:,.0f}x | "
          f"{size} | {note} |", flush=True)


def check(ok, what):
    if not ok:
        FAILURES.append(what)
        print(f"DISAGREES: {what}", flush=True)


# ----------------------------------------------------------------- extraction (eq. 5-10)

def literal_extract(y, fs, band, precision=1e-4, points=11):
    """Eq. 6-7 literally: np.correlate over every lag for each candidate frequency.

    Same candidate frequencies as pllsway (DFT grid in the band with two cycles at least,
    then 11-point refinement), same lags (one period) and normalisation (overlap).
    """
    y = np.asarray(y, float) - np.mean(y)
    n = y.size
    ey = np.cumsum((y * y)[::-1])[::-1]

    def rho_max(f):
        x = np.cos(2 * np.pi * f * np.arange(n) / fs)
        c = np.correlate(y, x, mode="full")[n - 1:]
        ex = np.cumsum(x * x)[n - 1 - np.arange(n)]
        rho = c / np.sqrt(ey * ex)
        L = min(int(np.ceil(fs / f)), n)
        j = int(np.argmax(rho[:L]))
        return rho[j], j

    df = fs / n
    lo, hi = max(band[0], 2 * fs / n), band[1]
    grid = np.arange(int(np.ceil(lo / df)), int(np.floor(hi / df)) + 1) * df
    vals = [rho_max(f) for f in grid]
    i = int(np.argmax([v[0] for v in vals]))
    best_f, (best_rho, best_j) = grid[i], vals[i]
    half = df
    while True:
        step = 2 * half / (points - 1)
        cand = np.unique(np.clip(best_f + np.linspace(-half, half, points), lo, hi))
        vals = [rho_max(f) for f in cand]
        i = int(np.argmax([v[0] for v in vals]))
        if vals[i][0] >= best_rho:
            best_f, (best_rho, best_j) = cand[i], vals[i]
        if step <= precision:
            break
        half = step
    return best_f, best_rho, best_j


def bench_extraction(repeat):
    rng = np.random.default_rng(1)
    n = 12000
    y = 1.2 * np.cos(2 * np.pi * 0.6137 * np.arange(n) / FS + 0.7) + rng.normal(0, 2, n)
    band = (0.25, 1.2)
    t0 = time.perf_counter()
    f_lit, rho_lit, lag_lit = literal_extract(y, FS, band)
    base = time.perf_counter() - t0
    from pllsway.signal.sinusoids import _grid_tables

    _grid_tables.cache_clear()  # the first call of a record length builds the grid tables
    first, _ = timed(lambda: extract_sinusoid(y, FS, band=band), 1)
    ours, s = timed(lambda: extract_sinusoid(y, FS, band=band), repeat)
    check(abs(s.freq - f_lit) <= 1e-4 and abs(s.rho - rho_lit) < 1e-9 and s.lag == lag_lit,
          f"extraction: ours ({s.freq}, {s.rho}, {s.lag}) vs literal ({f_lit}, {rho_lit}, "
          f"{lag_lit})")
    RATES.update(extraction=ours, extraction_ratio=base / ours)
    report("extraction, 120 s trial at 100 Hz (median)", base, ours, f"N = {n}, band "
           f"{band[0]}-{band[1]} Hz", f"same f, lag, rho; first call of this length "
           f"{first * 1e3:.2f} ms (builds the cached grid tables)")


# ----------------------------------------------------------------- PLL simulation

def plain_python_pll(model: PLLModel, u, fs):
    """The whole model, one sample at a time, in plain Python (baseline)."""
    n = len(u)
    T = 1.0 / fs
    w_q = 2 * math.pi * model.f_q_hz
    D = model.tau_d_s * fs
    sos = smoothing_filter(fs).tolist()
    zF = [[0.0, 0.0] for _ in sos]
    zA = [[0.0, 0.0] for _ in sos]
    # start the x_F filter in its steady state at omega_q (as scipy.signal.sosfilt_zi)
    from scipy.signal import sosfilt_zi
    zi = sosfilt_zi(np.asarray(sos))
    zF = [[w_q * zi[s][0], w_q * zi[s][1]] for s in range(len(sos))]

    def sosstep(z, x):
        for s, (b0, b1, b2, _a0, a1, a2) in enumerate(sos):
            y = b0 * x + z[s][0]
            z[s][0] = b1 * x - a1 * y + z[s][1]
            z[s][1] = b2 * x - a2 * y
            x = y
        return x

    c1 = model.tau_f_s / (model.tau_f_s + T)
    c2 = T * model.A_f / (model.tau_f_s + T)
    g1, g2, g3 = model.g
    ph = model.phi_q_rad - w_q * T
    xp = math.cos(ph)
    xf, om = 0.0, w_q
    cop = [0.0] * n
    for k in range(n):
        pos = min(max(k - D, 0.0), n - 1.0)
        k0 = int(math.floor(pos))
        fr = pos - k0
        ud = (1 - fr) * u[k0] + fr * u[min(k0 + 1, n - 1)]
        # implicit trapezoid step p = base + beta cos(p): predictor, then Newton steps until
        # the error left (~|beta| dn^2 / 2) is below 1e-12 rad, as pllsway's kernel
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
        xF = sosstep(zF, om)
        xA = sosstep(zA, 0.5 * math.pi * abs(ud))
        dw = xF - w_q
        cop[k] = (model.A_q_mm + g1 * xA + g2 * dw + g3 * xA * dw) * xp
    return np.array(cop)


MODEL = PLLModel(tau_d_s=0.25, f_q_hz=0.62, A_q_mm=0.6, phi_q_rad=0.3, tau_f_s=0.2, A_f=8.0,
                 g=(1.5, 0.1, 0.3))


def bench_simulation(repeat):
    n = 12000
    u = 1.2 * np.sin(2 * np.pi * 0.55 * np.arange(n) / FS)
    MODEL.simulate(u[:100], FS)  # compile outside the timing
    t0 = time.perf_counter()
    ref = plain_python_pll(MODEL, u.tolist(), FS)
    base = time.perf_counter() - t0
    ours, r = timed(lambda: MODEL.simulate(u, FS), repeat)
    check(np.allclose(r.cop, ref, rtol=1e-9, atol=1e-9),
          f"simulation: max |diff| {np.max(np.abs(r.cop - ref)):.3g} mm")
    report("PLL simulation, one 120 s trial", base, ours, f"N = {n}",
           f"{n / ours / 1e6:.1f} M sample-steps/s")
    return n / base  # baseline sample-steps per second


def bench_batch(base_rate, cases):
    n = 12000
    rng = np.random.default_rng(2)
    f = rng.uniform(0.3, 1.1, (cases, 1))
    A = rng.uniform(0.3, 2.0, (cases, 1))
    U = A * np.sin(2 * np.pi * f * np.arange(n) / FS)
    models = [PLLModel(tau_d_s=0.2, f_q_hz=0.6, A_q_mm=0.5, phi_q_rad=0.0,
                       tau_f_s=float(t), A_f=float(a), g=(1.0, 0.0, 0.2))
              for t, a in zip(rng.uniform(0.2, 2.0, cases), rng.uniform(2, 30, cases))]
    simulate_batch(models[:2], U[:2], FS)
    cores = os.cpu_count() or 1
    base = U.size / base_rate
    for label, signals in (("every signal", None), ("phase and x_p, as capture maps",
                                                    ("phase", "x_p"))):
        # the median of three runs, each allocating (and first touching) its outputs: the
        # first after a large free took up to twice as long as the next (2026-12-19); the
        # previous run's outputs are freed first, so that the peak memory (which the cohort
        # case reports for this process) is one run's
        times, r = [], None
        for _ in range(3):
            r = None
            t0 = time.perf_counter()
            r = simulate_batch(models, U, FS, signals=signals)
            times.append(time.perf_counter() - t0)
        ours = statistics.median(times)
        for b in (0, cases // 2, cases - 1):
            single = models[b].simulate(U[b], FS)
            name = "cop" if signals is None else "x_p"
            check(np.array_equal(getattr(single, name), getattr(r, name)[b]),
                  f"batch row {b} ({label}) differs from the single run")
        del r
        rate = U.size / ours
        RATES[label] = rate / cores
        report(f"batched simulation, {cases} cases, {label}", base, ours,
               f"{cases} x {n} samples", f"{rate / 1e6:.1f} M sample-steps/s on {cores} cores "
               f"= {rate / cores / 1e6:.1f} M per core")


# ----------------------------------------------------------------- cohort

def make_cohort(folder: Path, subjects: int):
    """A synthetic cohort of `subjects` subjects, 4 trials each, reused between runs."""
    from pllsway.io.cohort_folder import write_subject
    from pllsway.io.spec_table import demo_spec_path, read_spec_table
    from pllsway.study.synth import synthesize_subject

    stamp = folder / f".complete-{subjects}"
    if stamp.exists():
        return
    shutil.rmtree(folder, ignore_errors=True)
    specs = read_spec_table(demo_spec_path())
    for i in range(subjects):
        spec = specs[i % len(specs)]
        data, _ = synthesize_subject(spec, FS, seed=[7, i])
        write_subject(folder / f"P{i:04d}", data)
    stamp.write_text("ok")


def bench_cohort(subjects):
    from pllsway.app.run import default_jobs, run_cohort
    from pllsway.fit.subject import FitOptions

    cache = Path(os.environ.get("PLLSWAY_BENCH_CACHE",
                                Path(tempfile.gettempdir()) / "pllsway-bench"))
    t0 = time.perf_counter()
    make_cohort(cache / f"cohort-{subjects}", subjects)
    gen = time.perf_counter() - t0
    cohort = cache / f"cohort-{subjects}"
    out1, out2 = cache / "fit-serial", cache / "fit-parallel"
    small = min(subjects, 100)
    sub = cache / f"cohort-{small}-subset"
    if not (sub / ".done").exists():
        shutil.rmtree(sub, ignore_errors=True)
        sub.mkdir(parents=True)
        for p in sorted(cohort.glob("P*"))[:small]:
            shutil.copytree(p, sub / p.name)
        (sub / ".done").write_text("ok")
    for o in (out1, out2):
        shutil.rmtree(o, ignore_errors=True)
    t0 = time.perf_counter()
    run_cohort(sub, out1, FitOptions(), jobs=1)
    serial_small = time.perf_counter() - t0
    t0 = time.perf_counter()
    run = run_cohort(cohort, out2, FitOptions())
    ours = time.perf_counter() - t0
    serial = serial_small * subjects / small
    same = all((out1 / p.name / "model.json").read_bytes()
               == (out2 / p.name / "model.json").read_bytes() for p in sorted(sub.glob("P*")))
    check(same and not run.failures, "cohort: parallel and serial outputs differ or failed")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    kids = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024
    report(f"cohort fit + evaluation, {subjects} subjects x 4 trials", serial, ours,
           f"{subjects} subjects (generated in {gen:.0f} s)",
           f"baseline: 1 process, timed on {small} subjects and scaled; ours: "
           f"{default_jobs(subjects)} process(es) (the default --jobs), "
           f"{ours:.1f} s; peak RSS {peak:.0f} MB (parent), "
           f"{kids:.0f} MB (largest worker)")


# ----------------------------------------------------------------- the command line's start

def bench_startup(repeat):
    """`pllsway --help` and `--version` against `python -c "import numpy, click"` (the
    interpreter and the two libraries a command line of this kind needs): each a fresh
    process, so the ratio is what a user waits for. Target: within 2x of the baseline."""
    import subprocess

    def run(args):
        return lambda: subprocess.run(args, capture_output=True, check=True)

    base, _ = timed(run([sys.executable, "-c", "import numpy, click"]), repeat)
    for flag in ("--help", "--version"):
        ours, _ = timed(run([sys.executable, "-m", "pllsway.cli", flag]), repeat)
        ratio = ours / base
        target(f"pllsway {flag} within 2x of python -c 'import numpy, click'",
               f"{ours * 1e3:.0f} ms against {base * 1e3:.0f} ms", f"{ratio:.2f}x",
               ratio <= 2)
        print(f"| pllsway {flag} (fresh process) | {base * 1e3:,.0f} ms | {ours * 1e3:,.0f} ms "
              f"| {ratio:.2f}x the baseline's time | 1 process | target <= 2x: "
              f"{'met' if ratio <= 2 else 'NOT met'} |", flush=True)


#: Batched rates measured in this run (sample-steps per second per core), by label.
RATES: dict = {}


def bench_targets(base_rate) -> None:
    """The targets of the cases above: startup (recorded there), extraction, batches."""
    ext = RATES.get("extraction")
    if ext is not None:
        target("extraction of a 120 s trial <= 2 ms (stays)", f"{ext * 1e3:.2f} ms",
               f"{RATES['extraction_ratio']:,.0f}x the literal eq. 6", ext <= 0.002)
    per_core = RATES.get("phase and x_p, as capture maps")
    if per_core is not None:
        target("batched simulation >= 5e7 sample-steps/s/core", f"{per_core:.2g} per core",
               f"{per_core / base_rate:,.0f}x the plain Python loop", per_core >= 5e7)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__.split("\n")[0])
    ap.add_argument("--subjects", type=int, default=1000, help="cohort size (default 1000)")
    ap.add_argument("--quick", action="store_true", help="small sizes, for a smoke run")
    args = ap.parse_args(argv)
    repeat = 5 if args.quick else 21
    print(f"pllsway benchmarks on {platform.processor() or platform.machine()}, "
          f"{os.cpu_count()} cores, Python {platform.python_version()}, numpy {np.__version__}")
    print("| case | baseline | pllsway | ratio | size | notes |")
    print("|---|---|---|---|---|---|")
    bench_startup(5 if args.quick else 11)
    bench_extraction(repeat)
    base_rate = bench_simulation(repeat)
    bench_batch(base_rate, 200 if args.quick else 2000)
    bench_cohort(20 if args.quick else args.subjects)
    interactive_cases(repeat, args.quick, MODEL, check)
    bench_targets(base_rate)
    print_targets()
    if FAILURES:
        print(f"{len(FAILURES)} result(s) disagree with their baseline", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
