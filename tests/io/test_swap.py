"""The swap of results (`pllsway.io.swap`) killed at every step: the folder then holds the
earlier results whole (no journal yet) or, once the next run or reader recovers, the new
ones whole; never a mix."""

import json
import os
from pathlib import Path

import pytest

import pllsway.io.swap as swap
from pllsway.io.fit_folder import output_lock, read_fit_folder, stage_folder, swap_in
from pllsway.io.outputs import RUN_MARKER

TABLE = "subject,tau_d_s\n{}\nmean,0.2\nstd,\nn,1\n"


class Killed(BaseException):
    """The process dying at a step (not an Exception: nothing may catch it)."""


def _write(root: Path, files: dict) -> None:
    for rel, text in files.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text, encoding="utf-8")


OLD = {RUN_MARKER: '{"command": "fit", "run": 1}', "table.csv": TABLE.format("S1,0.1"),
       "errors.csv": "subject,kind,error\nX,input,bad\n",
       "S1/model.json": '{"old": 1}', "S1/trials.csv": "old", "GONE/model.json": '{"old": 1}',
       "GONE/trials.csv": "old", "SHARED/model.json": '{"old": 1}'}
FOREIGN = {"notes.txt": "mine", "SHARED/my-plot.png": "the user's"}
NEW = {RUN_MARKER: '{"command": "fit", "run": 2}', "table.csv": TABLE.format("S1,0.3\nADDED,0.3"),
       "S1/model.json": '{"new": 1}', "S1/trials.csv": "new", "ADDED/model.json": '{"new": 1}',
       "ADDED/trials.csv": "new", "SHARED/model.json": '{"new": 1}', "SHARED/trials.csv": "new"}


def _snapshot(out: Path) -> dict:
    """What a reader sees: every file but the swap's own and the lock."""
    return {str(p.relative_to(out)): p.read_text(encoding="utf-8") for p in out.rglob("*")
            if p.is_file() and not any(part.startswith(".") for part in
                                       p.relative_to(out).parts)}


def _folder(tmp_path: Path) -> Path:
    out = tmp_path / "fit"
    _write(out, {**OLD, **FOREIGN})
    _write(stage_folder(out), NEW)
    return out


def _steps(monkeypatch, kill_at: int | None, log: list) -> None:
    """Count the swap's steps (renames, removals, syncs); die at step `kill_at`."""
    for name, target in (("replace", os), ("_remove", swap), ("_sync", swap)):
        real = getattr(target, name)

        def step(*a, _real=real, _name=name):
            log.append((_name, os.path.basename(str(a[-1]))))
            if kill_at is not None and len(log) - 1 == kill_at:
                raise Killed
            return _real(*a)

        monkeypatch.setattr(target, name, step)


def test_the_swap_ends_old_or_new_whatever_step_it_dies_at(tmp_path, monkeypatch):
    old, new = {**OLD, **FOREIGN}, {**NEW, **FOREIGN}
    steps: list = []
    with monkeypatch.context() as m:
        out = _folder(tmp_path / "count")
        _steps(m, None, steps)
        swap_in(out / swap.STAGE_DIR, out)
    assert _snapshot(out) == new  # undisturbed, the swap gives the new results
    assert len(steps) > 15
    table = []
    for k, (what, name) in enumerate(steps):
        out = _folder(tmp_path / f"kill{k}")
        with monkeypatch.context() as m:
            _steps(m, k, [])
            with pytest.raises(Killed):
                swap_in(out / swap.STAGE_DIR, out)
        journal = swap.swap_pending(out)
        seen = _snapshot(out)
        if not journal:  # killed before the journal was written (untouched), or after
            assert seen in (old, new), (k, what, name)  # it was removed (all done)
        # the next run (or reader) takes the lock, which finishes the swap
        with output_lock(out):
            pass
        after = _snapshot(out)
        assert after == (new if journal or seen == new else old), (k, what, name)
        assert not [p.name for p in out.iterdir() if p.name.startswith(".pllsway")]
        table.append((k, what, name, "journal" if journal else "none",
                      "new" if after == new else "old"))
    print("\nstep  call     argument                  journal  outcome")
    for row in table:
        print("{:>4}  {:<8} {:<25} {:<8} {}".format(*row))
    assert {row[4] for row in table} == {"old", "new"}


def test_a_reader_finishes_an_interrupted_swap_before_reading(tmp_path, monkeypatch):
    out = _folder(tmp_path)
    steps: list = []
    with monkeypatch.context() as m:
        _steps(m, None, steps)
        swap_in(out / swap.STAGE_DIR, out)
    renames = [k for k, (what, name) in enumerate(steps) if what == "replace"
               and name == "table.csv"]
    out = _folder(tmp_path / "again")
    with monkeypatch.context() as m:
        _steps(m, renames[-1], [])  # dies with the old table gone and the new not in
        with pytest.raises(Killed):
            swap_in(out / swap.STAGE_DIR, out)
    assert not (out / "table.csv").exists() and swap.swap_pending(out)
    folder = read_fit_folder(out)  # recovers, then reads the new results
    assert folder.table_text == NEW["table.csv"] and folder.run["run"] == 2
    assert not swap.swap_pending(out)


def test_a_journal_that_leaves_the_folder_is_refused(tmp_path):
    out = tmp_path / "fit"
    out.mkdir()
    (out / swap.JOURNAL).write_text(json.dumps(
        {"phase": "fill", "clear": [], "fill": [["../../etc", "x"]]}))
    with pytest.raises(Exception, match="leaves the folder"):
        swap.recover_swap(out)


def test_a_stage_without_journal_is_a_leftover_removed_by_the_next_run(tmp_path):
    out = tmp_path / "fit"
    _write(out, OLD)
    _write(out / swap.STAGE_DIR, NEW)  # a run killed while it fitted
    with output_lock(out):
        assert not (out / swap.STAGE_DIR).exists()
    assert _snapshot(out) == OLD
