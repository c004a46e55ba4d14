"""Replacing the results in an output folder by new ones, so that a reader finds the old or
the new results whole, whenever the writing process dies.

A run that replaces results writes the new ones into a stage *inside* the output folder
(`STAGE_DIR`): the same file system as the results, whatever the folder is (a mount point, a
link to another disk, ``.``), and no write is needed beside it. The swap then goes in two
phases, each a list of renames, recorded first in a journal (`JOURNAL`, written atomically):

1. "clear": the earlier results the new ones replace (the run marker first) are renamed
   into `TRASH_DIR`, also inside the folder;
2. "fill": the new results are renamed from the stage into the folder (the run marker last).

Then the stage and the trash are removed and the journal last. Before the journal exists the
folder holds the old results untouched; once it exists the stage holds the new results
whole, and `recover_swap` (which the next writer and every reader run) finishes the renames
of the journal's phase: an interrupted swap always ends as the new results. A rename whose
source is gone was done; the phases keep a name of the old results (table.csv) and the
same name of the new ones from being confused. Leftovers of a run killed before its swap (a
stage without a journal) are removed by the next writer.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from ..errors import PllswayInputError

__all__ = ["STAGE_DIR", "TRASH_DIR", "JOURNAL", "SWAP_NAMES", "stage_in", "swap_in",
           "recover_swap", "swap_pending", "remove_leftovers"]

#: Where a run writes the results that will replace the folder's.
STAGE_DIR = ".pllsway-stage"
#: Where the replaced results go during a swap (removed after it).
TRASH_DIR = ".pllsway-old"
#: The record of a swap in progress.
JOURNAL = ".pllsway-swap.json"
#: The names of the swap's own entries in an output folder.
SWAP_NAMES = (STAGE_DIR, TRASH_DIR, JOURNAL)

_PHASES = ("clear", "fill")


def stage_in(out) -> Path:
    """An empty stage inside `out` (a stage left by a killed run is removed first; a swap
    it left half-done is finished first)."""
    out = Path(out)
    recover_swap(out)
    stage = out / STAGE_DIR
    _remove(stage)
    stage.mkdir()
    return stage


def swap_pending(out) -> bool:
    """Whether `out` holds the journal of an unfinished swap."""
    return (Path(out) / JOURNAL).is_file()


def swap_in(out, replaced, *, last: str | None = None, merge=()) -> None:
    """Replace the entries `replaced` of `out` by the contents of its stage (`stage_in`).

    Parameters
    ----------
    out : path-like
        The output folder.
    replaced : iterable of str
        Names of the entries of `out` that the new results replace (the old run marker
        among them); other entries are left alone.
    last : str, optional
        The name moved out first and in last (the run marker): a reader of a half-done swap
        without `recover_swap` finds no marker rather than the old one over new data.
    merge : iterable of str
        Folders of `out` kept (they hold files of someone else's) whose new files are
        renamed into them one by one.
    """
    out = Path(out)
    stage = out / STAGE_DIR
    merge = set(merge)
    old = sorted(set(replaced) - merge, key=lambda n: n != last)
    new = sorted((p.name for p in stage.iterdir()), key=lambda n: n == last)
    fill: list = []
    for name in new:
        if name in merge and (out / name).is_dir() and (stage / name).is_dir():
            fill += [[f"{name}/{c.name}", f"{name}/{c.name}"]
                     for c in sorted((stage / name).iterdir())]
        else:
            fill.append([name, name])
    _remove(out / TRASH_DIR)
    (out / TRASH_DIR).mkdir()
    journal = {"phase": "clear", "clear": [[n, n] for n in old], "fill": fill}
    _write_journal(out, journal)
    _run(out, journal)


def recover_swap(out) -> bool:
    """Finish the swap that `out`'s journal records, if any (idempotent); True when there
    was one. The caller holds the folder's lock."""
    out = Path(out)
    path = out / JOURNAL
    if not path.is_file():
        return False
    try:
        journal = json.loads(path.read_text(encoding="utf-8"))
        _check_journal(journal)
    except (OSError, ValueError) as exc:
        raise PllswayInputError(f"the record of an interrupted swap cannot be read ({exc}); "
                                f"the new results are in {STAGE_DIR}, the earlier ones in "
                                f"{TRASH_DIR}: move what you need, then remove {JOURNAL}",
                                source=path) from None
    _run(out, journal)
    return True


def remove_leftovers(out) -> None:
    """Remove a stage, trash or half-written journal that no journal refers to (a run
    killed before its swap, or as it began). The caller holds the folder's lock."""
    out = Path(out)
    if not swap_pending(out):
        for name in (STAGE_DIR, TRASH_DIR, f"{JOURNAL}.tmp"):
            _remove(out / name)


def _run(out: Path, journal: dict) -> None:
    """The renames of the journal from its phase on, then the clean-up."""
    start = _PHASES.index(journal["phase"])
    for phase in _PHASES[start:]:
        if phase != journal["phase"]:
            journal = {**journal, "phase": phase}
            _write_journal(out, journal)
        src, dst = (out, out / TRASH_DIR) if phase == "clear" else (out / STAGE_DIR, out)
        for a, b in journal[phase]:
            if os.path.lexists(src / a):
                os.replace(src / a, dst / b)
    _remove(out / STAGE_DIR)
    _remove(out / TRASH_DIR)
    (out / JOURNAL).unlink()
    _sync(out)


def _write_journal(out: Path, journal: dict) -> None:
    tmp = out / f"{JOURNAL}.tmp"
    with open(tmp, "w", encoding="utf-8") as fh:
        fh.write(json.dumps(journal))
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, out / JOURNAL)
    _sync(out)


def _check_journal(journal) -> None:
    """A journal as `swap_in` writes it: relative names that stay inside the folder."""
    if not isinstance(journal, dict) or journal.get("phase") not in _PHASES:
        raise ValueError("no phase 'clear' or 'fill'")
    for phase in _PHASES:
        pairs = journal.get(phase)
        if not isinstance(pairs, list):
            raise ValueError(f"no list of renames for {phase!r}")
        for pair in pairs:
            if (not isinstance(pair, list) or len(pair) != 2
                    or not all(isinstance(n, str) and _inside(n) for n in pair)):
                raise ValueError(f"a rename {pair!r} that leaves the folder")


def _inside(name: str) -> bool:
    parts = name.split("/")
    return bool(name) and len(parts) <= 2 and all(p not in ("", ".", "..") for p in parts) \
        and "\\" not in name and "\0" not in name


def _remove(path: Path) -> None:
    if path.is_symlink() or path.is_file():
        path.unlink()
    elif path.is_dir():
        shutil.rmtree(path)


def _sync(folder: Path) -> None:
    """Make the folder's renames durable (where the system can open a folder)."""
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:  # pragma: no cover - not on every system
        return
    try:
        os.fsync(fd)
    except OSError:  # pragma: no cover
        pass
    finally:
        os.close(fd)
