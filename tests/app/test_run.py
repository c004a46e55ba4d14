"""Cohort runs (`run_cohort`): interrupted and resumed, one bad subject among good ones,
serial, pool and Dask runs alike, the bootstrap's progress and reproducibility."""

import csv
import json
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from pllsway.cli import main


def read_rows(path):
    with open(path, newline="") as fh:
        return list(csv.DictReader(fh))


def outputs(folder):
    """Every data file of a fit folder (the provenance file excluded), by relative path."""
    return {str(p.relative_to(folder)): p.read_bytes() for p in sorted(folder.rglob("*"))
            if p.is_file() and p.name != "pllsway-run.json"}


def assert_complete(folder):
    for p in folder.rglob("*"):
        assert not p.name.endswith(".tmp"), f"temporary file left: {p}"
        if p.suffix == ".json":
            json.loads(p.read_text())
        if p.name == "trials.csv":
            rows = read_rows(p)
            assert len(rows) == 4 and all(r["B_model_mm"] is not None for r in rows)


def _default_sigint():
    """The child reacts to SIGINT as from a terminal, even when this test runs in a
    background job (whose children inherit SIGINT ignored)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


@pytest.mark.slow  # 12 s of processes signalled: make test-slow (CI runs it)
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM, signal.SIGKILL])
def test_interrupted_run_leaves_no_partial_file_and_resumes(demo_fit, tmp_path, sig):
    out = tmp_path / "out"
    # --jobs 1: a killed parent must not leave worker processes writing behind it
    proc = subprocess.Popen([sys.executable, "-m", "pllsway.cli", "fit", str(demo_fit / "cohort"),
                             "--out", str(out), "--jobs", "1"], stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, preexec_fn=_default_sigint)
    deadline = time.time() + 60
    while not (out / "S1" / "trials.csv").exists() and time.time() < deadline:
        time.sleep(0.005)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode != 0, "the run finished before it could be interrupted"
    if sig == signal.SIGINT:
        assert proc.returncode == 130 and b"interrupted" in err
    if sig == signal.SIGTERM:  # as SIGINT: one line, its own status, the lock removed
        assert proc.returncode == 143, err
        assert err.decode().strip() == "pllsway: error: terminated (SIGTERM)"
    if sig != signal.SIGKILL:
        assert not (out / ".pllsway.lock").exists()
    assert not (out / "table.csv").exists()
    assert_complete(out)
    r = CliRunner().invoke(main, ["fit", str(demo_fit / "cohort"), "--out", str(out), "--resume"])
    assert r.exit_code == 0, r.output
    assert "resumed" in r.stderr
    assert outputs(out) == outputs(demo_fit / "fit")


def test_resume_refits_changed_inputs(demo_fit, tmp_path):
    import shutil

    shutil.copytree(demo_fit / "cohort", tmp_path / "cohort")
    out = tmp_path / "out"
    assert CliRunner().invoke(main, ["fit", str(tmp_path / "cohort"), "--out",
                                     str(out)]).exit_code == 0
    meta = tmp_path / "cohort" / "S2" / "subject.toml"
    meta.write_text(meta.read_text() + "\nnote = \"edited\"\n")
    r = CliRunner().invoke(main, ["fit", str(tmp_path / "cohort"), "--out", str(out), "--resume"])
    assert r.exit_code == 0
    run = json.loads((out / "pllsway-run.json").read_text())
    assert "S2" not in run["resumed"] and "S1" in run["resumed"]


def test_one_bad_subject_does_not_stop_the_others(demo_fit, tmp_path):
    import shutil

    shutil.copytree(demo_fit / "cohort", tmp_path / "cohort")
    (tmp_path / "cohort" / "S3" / "trial_2.csv").write_text("time_s,platform_mm\n0,1\n")
    out = tmp_path / "out"
    r = CliRunner().invoke(main, ["fit", str(tmp_path / "cohort"), "--out", str(out)])
    assert r.exit_code == 3
    assert "subject S3 failed" in r.stderr and "trial_2.csv" in r.stderr
    errors = read_rows(out / "errors.csv")
    assert [e["subject"] for e in errors] == ["S3"] and errors[0]["kind"] == "input"
    table = read_rows(out / "table.csv")
    assert [t["subject"] for t in table] == ["S1", "S2", "S4", "S5", "S6", "S7", "S8", "S9",
                                             "mean", "std", "n"]
    assert not (out / "S3").exists()
    # an explicit option drops the bad trial instead, and says so in model.json
    r = CliRunner().invoke(main, ["fit", str(tmp_path / "cohort"), "--out", str(out),
                                  "--drop-bad-trials"])
    assert r.exit_code == 0
    model = json.loads((out / "S3" / "model.json").read_text())
    assert model["n_trials"] == 3
    assert any("trial_2.csv dropped" in w for w in model["warnings"])
    assert not (out / "errors.csv").exists()


@pytest.mark.slow  # 8 s of pools and a Dask cluster: make test-slow (CI runs it)
def test_parallel_and_dask_runs_equal_the_serial_run(demo_fit, tmp_path):
    """The same bytes fitted here alone, here and in workers started ahead (ready, so they
    take subjects too), by `--jobs 2`, and on a Dask cluster."""
    import shutil

    from pllsway.app.run import run_cohort
    from pllsway.app.workers import WorkerPool
    from pllsway.fit.subject import FitOptions

    cohort = tmp_path / "cohort"
    for s in ("S1", "S2", "S3", "S4"):
        shutil.copytree(demo_fit / "cohort" / s, cohort / s)
    serial, pool, jobs, dask_out = (tmp_path / n for n in ("serial", "pool", "jobs", "dask"))
    assert CliRunner().invoke(main, ["fit", str(cohort), "--out", str(serial),
                                     "--jobs", "1"]).exit_code == 0
    with WorkerPool(1) as workers:
        assert workers.wait_started(120)
        run_cohort(cohort, pool, FitOptions(), workers=workers)
    assert CliRunner().invoke(main, ["fit", str(cohort), "--out", str(jobs),
                                     "--jobs", "2"]).exit_code == 0
    from distributed import LocalCluster

    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None) as cluster:
        r = CliRunner().invoke(main, ["fit", str(cohort), "--out", str(dask_out),
                                      "--scheduler", cluster.scheduler_address])
    assert r.exit_code == 0, r.output
    assert outputs(pool) == outputs(serial) == outputs(jobs) == outputs(dask_out)
    assert outputs(serial)["S1/model.json"] == (demo_fit / "fit" / "S1" / "model.json"
                                                ).read_bytes()


def test_a_serial_run_shows_the_bootstrap_progress(demo_fit, tmp_path, monkeypatch):
    import shutil

    from pllsway.app import run as cohort_run
    from pllsway.fit.subject import FitOptions

    one = tmp_path / "one"
    src = sorted(p for p in (demo_fit / "cohort").iterdir() if p.is_dir())[0]
    shutil.copytree(src, one / src.name)
    seen = []

    def recorder(subject):
        def wrap(items):
            for r in items:
                seen.append((subject, r))
                yield r
        return wrap

    monkeypatch.setattr(cohort_run, "_replicate_bar", recorder)
    cohort_run.run_cohort(one, tmp_path / "fit", FitOptions(replicates=3), jobs=1,
                          progress=lambda items: items)
    # the replicate loop of the one subject went through the bar, every replicate
    assert [s for s, _ in seen] == [src.name] * 3


@pytest.mark.slow  # 7-8 s: make test is near its 5 minutes
def test_bootstrap_runs_are_byte_identical(demo_fit, tmp_path):
    import shutil

    cohort = tmp_path / "cohort"
    shutil.copytree(demo_fit / "cohort" / "S4", cohort / "S4")  # its fit determines g
    args = ["fit", str(cohort), "--method", "nls", "--ci", "--replicates", "4", "--seed", "3"]
    for name in ("a", "b"):
        r = CliRunner().invoke(main, [*args, "--out", str(tmp_path / name)])
        assert r.exit_code == 0, r.output
    # the wall time of the bootstrap goes to the provenance file only
    assert outputs(tmp_path / "a") == outputs(tmp_path / "b")
    run = json.loads((tmp_path / "a" / "pllsway-run.json").read_text())
    assert set(run["bootstrap_seconds"]) <= set(run["subjects"]) and run["bootstrap_seconds"]
    for subject in run["bootstrap_seconds"]:
        model = json.loads((tmp_path / "a" / subject / "model.json").read_text())
        assert "seconds" not in model["ci"]


def test_a_fresh_fit_replaces_an_earlier_one_and_force_spares_foreign_files(demo_fit,
                                                                           tmp_path):
    """Refitting into a folder leaves no subject of the earlier fit (the report would show
    it beside the new ones); files a fit did not write refuse the folder, and with --force
    they are left alone while the fit's own old outputs go."""
    import shutil

    cohort = tmp_path / "cohort"
    for s in ("S1", "S2"):
        shutil.copytree(demo_fit / "cohort" / s, cohort / s)
    shutil.copytree(demo_fit / "cohort" / "S3", tmp_path / "old" / "OLD")
    shutil.copytree(demo_fit / "cohort" / "S1", tmp_path / "old" / "S1")
    runner = CliRunner()
    out = tmp_path / "fit"
    assert runner.invoke(main, ["fit", str(tmp_path / "old"), "-o", str(out)]).exit_code == 0
    assert (out / "OLD" / "model.json").is_file()
    assert runner.invoke(main, ["fit", str(cohort), "-o", str(out)]).exit_code == 0
    assert sorted(p.name for p in out.iterdir() if p.is_dir()) == ["S1", "S2"]
    (out / "notes.txt").write_text("mine")
    (out / "S1" / "my-plot.png").write_bytes(b"png")
    r = runner.invoke(main, ["fit", str(cohort), "-o", str(out)])
    assert r.exit_code == 2 and "notes.txt" in r.output and "S1" in r.output
    r = runner.invoke(main, ["fit", str(tmp_path / "old"), "-o", str(out), "--force"])
    assert r.exit_code == 0, r.output
    assert (out / "notes.txt").read_text() == "mine"
    assert (out / "S1" / "my-plot.png").is_file()  # a subject folder holding a foreign file
    assert not (out / "S2").exists()  # the earlier fit's own subject is gone
    table = [r["subject"] for r in read_rows(out / "table.csv")]
    assert table[:2] == ["OLD", "S1"]
    # a folder pllsway never wrote (no run marker): --force writes there and deletes nothing
    theirs = tmp_path / "theirs"
    (theirs / "figures").mkdir(parents=True)
    (theirs / "figures" / "plot.png").write_bytes(b"png")
    (theirs / "table.csv").write_text("mine")
    (theirs / "mine").mkdir()
    (theirs / "mine" / "model.json").write_text("{}")
    r = runner.invoke(main, ["fit", str(cohort), "-o", str(theirs), "--force"])
    assert r.exit_code == 0, r.output
    assert (theirs / "figures" / "plot.png").is_file() and (theirs / "mine").is_dir()


def _children(pid):
    """Pids of the processes whose parent is `pid` (from /proc)."""
    import os

    out = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid and fields[0] != "Z":
                out.append(int(entry))
    return out


def _cmdline(pid) -> bytes:
    try:
        with open(f"/proc/{pid}/cmdline", "rb") as fh:
            return fh.read()
    except OSError:
        return b""


def _alive(pid):
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


@pytest.mark.slow
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGTERM])
def test_pool_workers_die_with_their_parent(demo_fit, tmp_path, sig):
    """Killing `fit --ci` (SIGKILL: no clean-up can run; SIGTERM) used to leave its workers
    writing subjects into --out 25 s later; they now exit within a second of their parent,
    and the folder is one that --resume completes (its marker says "running")."""
    import shutil

    cohort = tmp_path / "cohort"
    for s in ("S1", "S2", "S3", "S4"):
        shutil.copytree(demo_fit / "cohort" / s, cohort / s)
    out = tmp_path / "out"
    proc = subprocess.Popen([sys.executable, "-m", "pllsway.cli", "fit", str(cohort), "-o",
                             str(out), "--ci", "--replicates", "400", "--jobs", "3"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.time() + 90
        workers = []
        while time.time() < deadline and len(workers) < 2:
            workers = [p for p in _children(proc.pid) if b"spawn_main" in _cmdline(p)]
            time.sleep(0.2)
        assert len(workers) == 2, "the workers did not start"
        time.sleep(2)  # at work on the bootstrap
        proc.send_signal(sig)
        proc.wait()
        deadline = time.time() + 10
        while time.time() < deadline and any(_alive(p) for p in workers):
            time.sleep(0.1)
        assert not any(_alive(p) for p in workers)
        files = sorted(str(p) for p in out.rglob("*"))
        time.sleep(2)
        assert sorted(str(p) for p in out.rglob("*")) == files  # nothing writes any more
        assert json.loads((out / "pllsway-run.json").read_text())["status"] == "running"
    finally:
        proc.kill()


def test_resume_refuses_a_run_that_read_the_records_otherwise(demo_fit, tmp_path):
    """--resume after changing --max-gap reused the old results (exit 0) where a fresh run
    would differ: how the records are read is recorded and compared."""
    import shutil

    shutil.copytree(demo_fit / "cohort" / "S1", tmp_path / "cohort" / "S1")
    runner = CliRunner()
    args = ["fit", str(tmp_path / "cohort"), "-o", str(tmp_path / "out")]
    assert runner.invoke(main, args).exit_code == 0
    assert runner.invoke(main, args + ["--resume"]).exit_code == 0
    r = runner.invoke(main, args + ["--resume", "--max-gap", "0.5"])
    assert r.exit_code == 2 and "read the records with" in r.output, r.output
    r = runner.invoke(main, args + ["--resume", "--drop-bad-trials"])
    assert r.exit_code == 2 and "'drop_bad_trials': False" in r.output


def test_environment_errors_exit_4_and_unwritable_paths_exit_2(demo_fit, tmp_path,
                                                              monkeypatch):
    """A full disk is the machine's problem (exit 4, its own message), a path that cannot
    be written the user's (exit 2); both used to be "internal error" (exit 1)."""
    import errno
    import shutil

    from pllsway.app import run as run_module

    shutil.copytree(demo_fit / "cohort" / "S1", tmp_path / "cohort" / "S1")
    args = ["fit", str(tmp_path / "cohort"), "-o", str(tmp_path / "out"), "--jobs", "1"]

    def full(out, fit, inputs=None, extra=None):
        raise OSError(errno.ENOSPC, "No space left on device", str(out / "S1" / "model.json"))

    monkeypatch.setattr(run_module, "write_subject_fit", full)
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 4, r.output
    assert "environment: " in r.output and "the disk is full" in r.output
    assert not (tmp_path / "out").exists()

    def denied(out, fit, inputs=None, extra=None):
        raise PermissionError(errno.EACCES, "Permission denied", str(out / "S1"))

    monkeypatch.setattr(run_module, "write_subject_fit", denied)
    r = CliRunner().invoke(main, args)
    assert r.exit_code == 2 and "Permission denied" in r.output and "internal" not in r.output


def test_a_port_that_is_not_dask_is_refused_within_the_deadline(monkeypatch):
    """A listener that accepts and never answers used to hold the run past 100 s; the
    handshake now has a deadline of its own (shortened here)."""
    import socket

    pytest.importorskip("distributed")
    from pllsway.app import run as run_module
    from pllsway.errors import PllswayInputError

    monkeypatch.setattr(run_module, "DASK_HANDSHAKE_DEADLINE_S", 3.0)
    with socket.socket() as silent:
        silent.bind(("127.0.0.1", 0))
        silent.listen(5)
        address = f"tcp://127.0.0.1:{silent.getsockname()[1]}"
        t0 = time.time()
        with pytest.raises(PllswayInputError, match="cannot reach the Dask scheduler"):
            run_module._dask_client(__import__("distributed").Client, address)
        assert time.time() - t0 < 3.0 + 2.0


def test_a_run_owns_its_output_folder_while_it_writes(demo_fit, tmp_path):
    """Two runs into one --out mixed their files (both exit 0); a run now holds a lock
    file: a live holder refuses the second run, a stale one (its process gone) is taken
    over, and the lock is gone when the run ends."""
    import json
    import shutil
    import socket

    shutil.copytree(demo_fit / "cohort" / "S1", tmp_path / "cohort" / "S1")
    out = tmp_path / "out"
    runner = CliRunner()
    args = ["fit", str(tmp_path / "cohort"), "-o", str(out)]
    assert runner.invoke(main, args).exit_code == 0
    assert not (out / ".pllsway.lock").exists()
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"])
    try:  # a live run (another process) holds the lock
        (out / ".pllsway.lock").write_text(json.dumps({"pid": other.pid,
                                                       "host": socket.gethostname()}))
        r = runner.invoke(main, args)
        assert r.exit_code == 2 and f"another pllsway run (pid {other.pid}" in r.output
        assert (out / "S1" / "model.json").is_file()  # the holder's folder is untouched
    finally:
        other.kill()
        other.wait()
    r = runner.invoke(main, args)  # its process is gone: the lock is stale
    assert r.exit_code == 0, r.output
    assert not (out / ".pllsway.lock").exists()


def test_a_failed_rerun_leaves_the_earlier_results_as_they_were(demo_fit, tmp_path,
                                                                monkeypatch):
    """A rerun over good results that fails (no subject can be fitted, or the scheduler
    cannot be reached) used to delete S1/ and leave a "running" marker beside the old
    table.csv; a first run that fails into an empty folder left the marker behind."""
    import shutil

    from pllsway.app import run as run_module

    monkeypatch.setattr(run_module, "DASK_CONNECT_TIMEOUT_S", 1.0)  # no scheduler there

    cohort, bad = tmp_path / "cohort", tmp_path / "bad"
    for s in ("S1", "S2"):
        shutil.copytree(demo_fit / "cohort" / s, cohort / s)
        shutil.copytree(demo_fit / "cohort" / s, bad / s)
        (bad / s / "trial_1.csv").write_text("time_s,platform_mm,cop_mm\n0,0,x\n")
    out = tmp_path / "out"
    runner = CliRunner()
    assert runner.invoke(main, ["fit", str(cohort), "-o", str(out)]).exit_code == 0
    before = {str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*") if p.is_file()}
    for args in (["fit", str(bad), "-o", str(out)],
                 ["fit", str(cohort), "-o", str(out), "--scheduler", "tcp://127.0.0.1:9"]):
        r = runner.invoke(main, args)
        assert r.exit_code == 2, r.output
        after = {str(p.relative_to(out)): p.read_bytes() for p in out.rglob("*")
                 if p.is_file()}
        assert after == before  # the marker included: still "finished"
        # no stage left, inside the folder (where it is now) or beside it (where it was)
        assert not list(tmp_path.glob(".out.pllsway-new*"))
        assert not list(out.glob(".pllsway-*"))
    # a rerun that succeeds replaces the results (here: other options)
    assert runner.invoke(main, ["fit", str(cohort), "-o", str(out), "--rho-threshold",
                                "0.3"]).exit_code == 0
    assert json.loads((out / "S1" / "model.json").read_text())["options"][
        "lock_rho_threshold"] == 0.3
    empty = tmp_path / "empty"
    empty.mkdir()
    assert runner.invoke(main, ["fit", str(bad), "-o", str(empty)]).exit_code == 2
    assert empty.is_dir() and not any(empty.iterdir())  # the user's folder stays, empty
    fresh = tmp_path / "fresh"
    assert runner.invoke(main, ["fit", str(bad), "-o", str(fresh)]).exit_code == 2
    assert not fresh.exists()  # the run made it: nothing is left


def test_a_bug_in_every_subject_is_exit_1_not_bad_input(demo_fit, tmp_path, monkeypatch):
    """When no subject could be fitted because of a bug (here: a patched estimator that
    raises), the run said "bad input" (exit 2); a bug is exit 1, whatever failed with it."""
    import shutil

    from pllsway.app import run as run_module

    for s in ("S1", "S2"):
        shutil.copytree(demo_fit / "cohort" / s, tmp_path / "cohort" / s)
    (tmp_path / "cohort" / "S2" / "trial_1.csv").write_text("time_s,platform_mm\n0,1\n")

    def broken(*args, **kwargs):
        raise ZeroDivisionError("a bug")

    monkeypatch.setattr(run_module, "estimate_with_intervals", broken)
    r = CliRunner().invoke(main, ["fit", str(tmp_path / "cohort"), "--out",
                                  str(tmp_path / "out"), "--jobs", "1"])
    assert r.exit_code == 1, r.stderr
    assert r.stderr.strip().splitlines() == [
        "pllsway: error: internal error: no subject could be fitted (subject S1: "
        "ZeroDivisionError: a bug) (set PLLSWAY_DEBUG=1 for the traceback)"]


def test_the_default_is_every_core_and_at_most_one_process_a_subject(monkeypatch):
    """No estimate of a pool's cost: the workers take subjects only once they have started
    (tests/app/test_workers.py), so the default is every core, one process a subject."""
    from pllsway.app import run as run_module

    monkeypatch.setattr(run_module, "usable_cores", lambda: 4)
    assert run_module.default_jobs(9) == 4
    assert run_module.default_jobs(2) == 2 and run_module.default_jobs(1) == 1
    assert run_module.default_jobs() == 4  # nothing known of the work: every core


def _two_subjects(demo_fit, tmp_path):
    cohort = tmp_path / "cohort"
    for s in ("S1", "S2"):
        shutil.copytree(demo_fit / "cohort" / s, cohort / s)
    return cohort


@pytest.mark.parametrize("dot", [".", "./"])
def test_a_rerun_into_the_current_folder_keeps_the_results(demo_fit, tmp_path, monkeypatch,
                                                           dot):
    # the stage was out.parent / ".{name}.pllsway-new": for out "." that lies inside out,
    # and clearing out removed it with the new results after the earlier ones
    cohort = _two_subjects(demo_fit, tmp_path)
    out = tmp_path / "out"
    out.mkdir()
    monkeypatch.chdir(out)
    for rho in ("0.3", "0.4"):
        r = CliRunner().invoke(main, ["fit", str(cohort), "-o", dot, "--rho-threshold", rho])
        assert r.exit_code == 0, r.output
        model = json.loads((out / "S2" / "model.json").read_text())
        assert model["options"]["lock_rho_threshold"] == float(rho)
    assert sorted(p.name for p in out.iterdir()) == ["S1", "S2", "pllsway-run.json",
                                                     "table.csv"]


@pytest.mark.skipif(not Path("/dev/shm").is_dir() or
                    os.stat("/dev/shm").st_dev == os.stat(Path.home()).st_dev
                    and os.stat("/dev/shm").st_dev == os.stat("/tmp").st_dev,
                    reason="no second file system at hand")
def test_a_rerun_into_a_link_to_another_file_system_keeps_the_results(demo_fit, tmp_path):
    # the rename from a stage on the link's own file system failed ("Invalid cross-device
    # link") after the earlier results were gone
    cohort = _two_subjects(demo_fit, tmp_path)
    target = Path(tempfile.mkdtemp(dir="/dev/shm"))
    try:
        assert os.stat(target).st_dev != os.stat(tmp_path).st_dev
        link = tmp_path / "out"
        link.symlink_to(target)
        for rho in ("0.3", "0.4"):
            r = CliRunner().invoke(main, ["fit", str(cohort), "-o", str(link), "--rho-threshold",
                                          rho])
            assert r.exit_code == 0, r.output
            model = json.loads((target / "S1" / "model.json").read_text())
            assert model["options"]["lock_rho_threshold"] == float(rho)
        assert not [p for p in target.iterdir() if p.name.startswith(".")]
    finally:
        shutil.rmtree(target)


@pytest.mark.slow  # a pool killed mid-fit: make test-slow (CI runs it)
def test_sigterm_during_a_rerun_in_a_pool_keeps_the_earlier_results(demo_fit, tmp_path):
    # SIGTERM (timeout, systemd, docker, Slurm) ended the run with -15 and no message,
    # a "leaked semaphore" warning, and the lock and the stage left behind
    cohort = _two_subjects(demo_fit, tmp_path)
    for s in ("S3", "S4"):
        shutil.copytree(demo_fit / "cohort" / s, cohort / s)
    out = tmp_path / "out"
    assert CliRunner().invoke(main, ["fit", str(cohort), "-o", str(out)]).exit_code == 0
    before = outputs(out)
    proc = subprocess.Popen([sys.executable, "-m", "pllsway.cli", "fit", str(cohort), "-o",
                             str(out), "--method", "nls", "--jobs", "2"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    stage = out / ".pllsway-stage"
    deadline = time.time() + 60
    while not any(stage.glob("*/model.json")) and time.time() < deadline:
        time.sleep(0.005)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert err.decode().strip() == "pllsway: error: terminated (SIGTERM)"
    assert outputs(out) == before
    assert sorted(p.name for p in out.iterdir() if p.name.startswith(".")) == []


def test_a_report_of_an_interrupted_first_run_says_how_to_finish_it(demo_fit, tmp_path):
    # it said "not a pllsway fit", with no hint of --resume
    cohort = _two_subjects(demo_fit, tmp_path)
    out = tmp_path / "out"
    assert CliRunner().invoke(main, ["fit", str(cohort), "-o", str(out)]).exit_code == 0
    (out / "table.csv").unlink()  # as a run killed before its table
    marker = json.loads((out / "pllsway-run.json").read_text())
    (out / "pllsway-run.json").write_text(json.dumps({**marker, "status": "running"}))
    r = CliRunner().invoke(main, ["report", str(out)])
    assert r.exit_code == 2
    assert "was interrupted before it ended" in r.output and "with --resume" in r.output
