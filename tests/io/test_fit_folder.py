"""The output folder of a fit (`pllsway.io.fit_folder`): which of its entries a fit wrote
and which are someone else's, clearing only the fit's own, refusing a folder with foreign
files unless forced, the lock a run holds, reading the top of a fit's folder back, and the
staging folder a rerun writes into and swaps in (docs/robustness.md)."""

import json
import os
import socket
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pllsway.errors import PllswayInputError
from pllsway.io.fit_folder import (
    LOCK_FILE,
    check_fit_output,
    check_subject_names,
    clear_fit_outputs,
    figures_folder,
    foreign_entries,
    has_fit_outputs,
    output_lock,
    read_fit_folder,
    stage_folder,
    swap_in,
)
from pllsway.io.outputs import RUN_MARKER

HEADER = ("subject,tau_d_s,f_q_hz,A_q_mm,tau_f_s,A_f,lock_pct,E_theta_deg,E_a_mm,"
          "design_determined,adequate,flagged\n")


def _table(*subjects):
    """table.csv text: a row per subject, then the mean, std and n rows."""
    rows = [f"{s},0.2,0.6,0.5,0.2,6,100,5,0.1,,yes,\n" for s in subjects]
    rows += [f"{s},0.2,0.6,0.5,0.2,6,100,5,0.1,,,\n" for s in ("mean", "std", "n")]
    return HEADER + "".join(rows)


def _fit_folder(out, subjects=("S1", "S2"), marker=None):
    """What a fit writes: the run marker, table.csv and a folder per subject."""
    out.mkdir(parents=True, exist_ok=True)
    (out / RUN_MARKER).write_text(json.dumps(marker if marker is not None else
                                             {"command": "fit", "status": "finished"}))
    (out / "table.csv").write_text(_table(*subjects))
    for s in subjects:
        s = s[1:] if s.startswith("'") else s  # the folder of a row quoted as a formula
        (out / s).mkdir()
        (out / s / "model.json").write_text("{}")
        (out / s / "trials.csv").write_text("trial\n1\n")
    return out


def _names(paths):
    return [p.name for p in paths]


def test_a_fit_s_own_entries_are_not_foreign(tmp_path):
    out = _fit_folder(tmp_path / "fit")
    (out / "errors.csv").write_text("subject,kind,error\n")
    (out / "report.html").write_text("<html>")
    (out / "figures").mkdir()
    for name in ("fig1.png", "fig1.svg", "figures.pdf", ".fig2.png.tmp"):
        (out / "figures" / name).write_bytes(b"x")
    (out / "S3").mkdir()  # a subject whose write was interrupted: nothing, or temporaries
    (out / "S4").mkdir()
    (out / "S4" / ".model.json.tmp").write_text("{")
    (out / ".table.csv.tmp").write_text("")
    (out / ".figures.pllsway-new").mkdir()  # a report's staging folder, as it was
    (out / ".pllsway-stage").mkdir()  # a rerun's stage, and a swap's own entries
    (out / ".pllsway-old").mkdir()
    (out / ".pllsway-swap.json").write_text("{}")
    (out / LOCK_FILE).write_text("{}")
    assert foreign_entries(out) == []


@pytest.mark.parametrize("make, foreign", [
    (lambda out: (out / "notes.txt").write_text("mine"), "notes.txt"),
    (lambda out: (out / "S1" / "my-plot.png").write_bytes(b"png"), "S1"),
    (lambda out: (out / "figures").mkdir() or (out / "figures" / "data.txt").write_text("x"),
     "figures"),
    (lambda out: (out / "report.html").mkdir(), "report.html"),  # a folder, not the file
    (lambda out: (out / "S5").mkdir() or
     (out / "S5" / "model.json").symlink_to(out / "S1" / "model.json"),
     "S5"),  # a subject folder whose model.json is a link
    (lambda out: (out / "S9").symlink_to(out / "S1"), "S9"),  # a subject folder that is a link
    (lambda out: (out / "table.csv").unlink() or (out / "table.csv").symlink_to(
        out / "S1" / "trials.csv"), "table.csv"),
])
def test_entries_a_fit_did_not_write_are_foreign(tmp_path, make, foreign):
    out = _fit_folder(tmp_path / "fit")
    make(out)
    assert _names(foreign_entries(out)) == [foreign]


def test_without_the_run_marker_every_entry_is_foreign(tmp_path):
    out = _fit_folder(tmp_path / "fit")
    (out / RUN_MARKER).unlink()
    assert _names(foreign_entries(out)) == ["S1", "S2", "table.csv"]  # sorted
    assert foreign_entries(tmp_path / "nowhere") == []
    (tmp_path / "tmp-only").mkdir()
    (tmp_path / "tmp-only" / ".x.tmp").write_text("")  # what an interrupted write left
    assert foreign_entries(tmp_path / "tmp-only") == []


def test_clear_removes_only_the_fit_s_own_outputs(tmp_path):
    out = _fit_folder(tmp_path / "fit")
    (out / "errors.csv").write_text("subject,kind,error\n")
    (out / "figures").mkdir()
    (out / "figures" / "a.png").write_bytes(b"x")
    (out / ".table.csv.tmp").write_text("")
    (out / "notes.txt").write_text("mine")
    (out / "S2" / "my-plot.png").write_bytes(b"png")  # S2 now holds a foreign file
    (out / LOCK_FILE).write_text("{}")
    clear_fit_outputs(out)
    left = sorted(str(p.relative_to(out)) for p in out.rglob("*"))
    assert left == [LOCK_FILE, "S2", "S2/model.json", "S2/my-plot.png", "S2/trials.csv",
                    "notes.txt", RUN_MARKER]


def test_clear_removes_nothing_without_the_run_marker(tmp_path):
    out = _fit_folder(tmp_path / "fit")
    (out / RUN_MARKER).unlink()
    before = sorted(out.rglob("*"))
    clear_fit_outputs(out)
    assert sorted(out.rglob("*")) == before
    clear_fit_outputs(tmp_path / "nowhere")  # nothing there: nothing to do
    assert not (tmp_path / "nowhere").exists()


def test_check_fit_output_refuses_foreign_files_unless_forced(tmp_path):
    out = _fit_folder(tmp_path / "fit")
    check_fit_output(out)  # the fit's own files only
    check_fit_output(tmp_path / "new")  # a folder still to be made
    for name in ("a.txt", "b.txt", "c.txt", "d.txt"):
        (out / name).write_text("mine")
    with pytest.raises(PllswayInputError) as err:
        check_fit_output(out)
    assert err.value.parameter == "out"
    assert "holds files a fit did not write (a.txt, b.txt, c.txt ...)" in err.value.problem
    assert "d.txt" not in err.value.problem  # three are named
    check_fit_output(out, force=True)


@pytest.mark.parametrize("where", ["same", "inside", "holds"])
def test_check_fit_output_refuses_the_cohort_even_when_forced(tmp_path, where):
    cohort = tmp_path / "cohort"
    (cohort / "S1").mkdir(parents=True)
    out = {"same": cohort, "inside": cohort / "fit", "holds": tmp_path}[where]
    with pytest.raises(PllswayInputError, match="is, holds or lies in the cohort folder"):
        check_fit_output(out, cohort, force=True)
    check_fit_output(tmp_path / "fit", cohort)  # a sibling is fine


def test_subject_names_that_are_the_fit_s_own_files_are_refused():
    check_subject_names(["S1", "figures2", "tables.csv"])
    with pytest.raises(PllswayInputError, match="subject folder.s. figures, table.csv:"):
        check_subject_names(["S1", "table.csv", "figures"])


def test_figures_folder_is_made_and_refused_when_it_holds_other_files(tmp_path):
    folder = figures_folder(tmp_path)
    assert folder == tmp_path / "figures" and folder.is_dir()
    (folder / "a.png").write_bytes(b"x")
    assert figures_folder(tmp_path) == folder  # its own figures are fine
    (folder / "notes.txt").write_text("mine")
    with pytest.raises(PllswayInputError, match="holds files a report did not write"):
        figures_folder(tmp_path)


def test_has_fit_outputs_needs_a_table_or_a_subject_model(tmp_path):
    out = tmp_path / "out"
    assert not has_fit_outputs(out)
    out.mkdir()
    (out / "S1").mkdir()
    (out / "S1" / "trials.csv").write_text("trial\n")
    assert not has_fit_outputs(out)  # a subject without its model.json
    (out / "S1" / "model.json").write_text("{}")
    assert has_fit_outputs(out)
    (out / "S1" / "model.json").unlink()
    (out / "table.csv").write_text(_table())
    assert has_fit_outputs(out)


def _lock_of(pid, host=None):
    return json.dumps({"pid": pid, "host": host or socket.gethostname()})


def test_the_lock_holds_this_process_s_pid_and_is_removed_at_the_end(tmp_path):
    with output_lock(tmp_path) as lock:
        assert lock == tmp_path / LOCK_FILE
        held = json.loads(lock.read_text())
        assert {k: held[k] for k in ("pid", "host")} == {"pid": os.getpid(),
                                                         "host": socket.gethostname()}
        # its start time, which tells this process from a later one given the same pid
        assert held["started"] == Path(f"/proc/{os.getpid()}/stat").read_text().rsplit(
            ")", 1)[1].split()[19]
    assert not lock.exists()
    with pytest.raises(RuntimeError, match="inside"):
        with output_lock(tmp_path):
            raise RuntimeError("inside")
    assert not (tmp_path / LOCK_FILE).exists()  # removed when the run fails too


def test_a_live_holder_refuses_a_second_run(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time\nfrom pllsway.io.fit_folder import "
         "output_lock\nwith output_lock(sys.argv[1]):\n    print('held', flush=True)\n"
         "    time.sleep(60)", str(tmp_path)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(PllswayInputError,
                           match=rf"another pllsway run \(pid {holder.pid} on") as err:
            with output_lock(tmp_path):
                pass
        assert err.value.parameter == "out"
        assert (tmp_path / LOCK_FILE).exists()  # the holder's lock is left alone
    finally:
        holder.kill()
        holder.wait()
        holder.stdout.close()


def test_the_lock_is_reentrant_within_the_process_that_holds_it(tmp_path):
    # a report holds its fit folder's lock and reads the fit, which may finish a swap
    with output_lock(tmp_path) as lock:
        with output_lock(tmp_path):
            assert lock.exists()
        assert lock.exists()  # the inner hold leaves the lock to the outer one
    assert not lock.exists()


def test_a_lock_of_another_machine_is_not_taken_over(tmp_path):
    (tmp_path / LOCK_FILE).write_text(_lock_of(1, host="elsewhere.invalid"))
    with pytest.raises(PllswayInputError, match=r"\(pid 1 on elsewhere.invalid\)"):
        with output_lock(tmp_path):
            pass


def test_a_stale_lock_is_taken_over(tmp_path):
    gone = subprocess.Popen([sys.executable, "-c", "pass"])
    gone.wait()  # its pid now names no process
    (tmp_path / LOCK_FILE).write_text(_lock_of(gone.pid))
    with output_lock(tmp_path) as lock:
        assert json.loads(lock.read_text())["pid"] == os.getpid()
    assert not lock.exists()


@pytest.mark.parametrize("pid", ["99999999999", "1e30", "0", "-1", "true", '"12"', "1.5"])
def test_a_lock_naming_a_pid_no_system_gives_is_broken_not_held(tmp_path, pid):
    # 99999999999 and 1e30 made the run fail (OverflowError); 0, -1 and true counted as alive
    lock = tmp_path / LOCK_FILE
    lock.write_text(f'{{"pid": {pid}, "host": "{socket.gethostname()}"}}')
    old = time.time() - 60
    os.utime(lock, (old, old))
    with output_lock(tmp_path):
        assert json.loads(lock.read_text())["pid"] == os.getpid()


def test_a_lock_whose_pid_another_program_now_has_is_taken_over(tmp_path):
    # after a restart the pid of a dead run's lock can name a live process of another
    # program: its start time differs from the one the lock recorded
    other = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(30)"])
    try:
        (tmp_path / LOCK_FILE).write_text(json.dumps(
            {"pid": other.pid, "host": socket.gethostname(), "started": "1"}))
        with output_lock(tmp_path) as lock:
            assert json.loads(lock.read_text())["pid"] == os.getpid()
        # with its own start time the same pid is a live holder
        started = Path(f"/proc/{other.pid}/stat").read_text().rsplit(")", 1)[1].split()[19]
        (tmp_path / LOCK_FILE).write_text(json.dumps(
            {"pid": other.pid, "host": socket.gethostname(), "started": started}))
        with pytest.raises(PllswayInputError, match=f"pid {other.pid} on"):
            with output_lock(tmp_path):
                pass
    finally:
        other.kill()
        other.wait()


def test_a_broken_lock_is_waited_on_while_fresh_and_taken_over_when_old(tmp_path):
    lock = tmp_path / LOCK_FILE
    lock.write_text("{")  # being written this instant, or left by a crash
    with pytest.raises(PllswayInputError, match=r"another pllsway run \(pid None on \?\)"):
        with output_lock(tmp_path):
            pass
    old = time.time() - 60  # the rule: older than 10 s is left broken by a crash
    os.utime(lock, (old, old))
    with output_lock(tmp_path):
        assert json.loads(lock.read_text())["pid"] == os.getpid()


def test_read_fit_folder_lists_subjects_in_the_table_s_order(tmp_path):
    cohort = tmp_path / "cohort"
    cohort.mkdir()
    marker = {"command": "fit", "cohort": str(cohort),
              "read_options": {"max_gap_s": 0.5, "drop_bad_trials": True, "other": 1}}
    out = _fit_folder(tmp_path / "fit", subjects=("S2", "'=SUM", "S10", "S1"), marker=marker)
    f = read_fit_folder(out)
    # the table's order, not sorted; a formula-quoted id read back without its quote
    assert f.subjects == ["S2", "=SUM", "S10", "S1"]
    assert f.table_text == _table("S2", "'=SUM", "S10", "S1")
    assert f.run == marker and f.cohort == cohort
    assert f.read_options == {"max_gap_s": 0.5, "drop_bad_trials": True}
    assert f.failures == [] and f.path == out


def test_read_fit_folder_reads_errors_csv(tmp_path):
    out = _fit_folder(tmp_path / "fit", subjects=("S1",))
    (out / "errors.csv").write_text('subject,kind,error\nS2,input,"a.csv: bad, very"\n'
                                    "S3,internal,boom\n")
    assert read_fit_folder(out).failures == [
        {"subject": "S2", "kind": "input", "error": "a.csv: bad, very"},
        {"subject": "S3", "kind": "internal", "error": "boom"}]


@pytest.mark.parametrize("marker", [None, "{not json", "[1, 2]", b"\xff\xfe{}"])
def test_an_unreadable_run_marker_gives_no_provenance(tmp_path, marker):
    out = _fit_folder(tmp_path / "fit", subjects=("S1",))
    path = out / RUN_MARKER
    if marker is None:
        path.unlink()
    elif isinstance(marker, bytes):
        path.write_bytes(marker)  # not UTF-8
    else:
        path.write_text(marker)
    f = read_fit_folder(out)
    assert f.run == {} and f.cohort is None and f.read_options == {}
    assert f.subjects == ["S1"]  # the results are read all the same


def test_a_cohort_that_is_gone_and_odd_read_options_are_left_out(tmp_path):
    marker = {"cohort": str(tmp_path / "gone"), "read_options": "max_gap_s=1"}
    f = read_fit_folder(_fit_folder(tmp_path / "fit", subjects=("S1",), marker=marker))
    assert f.run == marker and f.cohort is None and f.read_options == {}


def test_a_folder_without_table_csv_is_refused(tmp_path):
    out = _fit_folder(tmp_path / "fit")
    (out / "table.csv").unlink()
    with pytest.raises(PllswayInputError, match="no table.csv: not the output folder") as err:
        read_fit_folder(out)
    assert err.value.source == out
    (out / "table.csv").mkdir()  # a folder of that name is no table either
    with pytest.raises(PllswayInputError, match="no table.csv"):
        read_fit_folder(out)


@pytest.mark.parametrize("name", ["mean", "std", "n"])
def test_a_subject_named_like_a_summary_row_is_refused(name):
    # table.csv tells its summary rows from subjects by name: such a subject would be
    # read back as a summary row
    with pytest.raises(PllswayInputError, match="summary rows"):
        check_subject_names(["S1", name])


def test_stage_folder_is_empty_and_inside_the_folder(tmp_path):
    # inside: on the folder's own file system (a mount point, a link to another disk), and
    # no write beside it (a parent that cannot be written)
    out = tmp_path / "fit"
    out.mkdir()
    stage = stage_folder(out)
    assert stage == out / ".pllsway-stage" and stage.is_dir()
    (stage / "S1").mkdir()
    (stage / "S1" / "model.json").write_text("{}")  # what a killed run left
    assert stage_folder(out) == stage and list(stage.iterdir()) == []
    stage.rmdir()
    stage.write_text("a file in its place")
    assert stage_folder(out).is_dir()


def test_swap_in_replaces_the_fit_s_outputs_and_spares_foreign_files(tmp_path, monkeypatch):
    out = _fit_folder(tmp_path / "fit", subjects=("S1", "OLD"))
    (out / "errors.csv").write_text("subject,kind,error\nX,input,bad\n")
    (out / "notes.txt").write_text("mine")
    (out / "S1" / "my-plot.png").write_bytes(b"png")
    stage = stage_folder(out)
    _fit_folder(stage, subjects=("S1", "NEW"), marker={"command": "fit", "run": 2})
    (stage / "S1" / "model.json").write_text('{"new": true}')
    moved = []
    replace = os.replace
    monkeypatch.setattr(os, "replace", lambda a, b: moved.append(os.path.basename(b))
                        or replace(a, b))
    swap_in(stage, out)
    assert moved[-1] == RUN_MARKER  # the run marker last: it says the run is complete
    assert not stage.exists()
    assert sorted(p.name for p in out.iterdir()) == ["NEW", "S1", "notes.txt", RUN_MARKER,
                                                     "table.csv"]  # OLD and errors.csv gone
    assert (out / "S1" / "model.json").read_text() == '{"new": true}'
    assert (out / "S1" / "my-plot.png").read_bytes() == b"png"
    assert (out / "notes.txt").read_text() == "mine"
    assert json.loads((out / RUN_MARKER).read_text())["run"] == 2
    assert (out / "table.csv").read_text() == _table("S1", "NEW")
