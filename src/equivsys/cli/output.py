"""The output folders of the commands: which files in a folder equivsys wrote (a run's or an
identify result's), a killed run's leftovers, the check of ``run --out`` and ``identify --out``
before anything is replaced, and the list of the files a command wrote."""

from __future__ import annotations

import os
from pathlib import Path

from equivsys.cli.args import UsageError

#: Names of a run folder's own files (besides the figures listed in summary.json).
_RUN_FILES = ("summary.json", "timeseries.csv", "parameters.csv")


def _own_files(out: Path) -> dict[str, list[str]]:
    """The files equivsys wrote in ``out``, by what wrote them: ``"another run"`` (the names
    ``summary.json`` lists, or the known names) and ``"an identify result"`` (those
    ``fit.json`` lists, or the names :data:`equivsys.fit_file.FILES`), each list starting
    with the file that lists the others; kinds with no file there are left out."""
    import json

    from equivsys.fit_file import FILES

    found = {}
    for what, index, known in (("another run", "summary.json", _RUN_FILES),
                               ("an identify result", "fit.json", FILES)):
        names = {n for n in known if (out / n).is_file()}
        try:
            listed = json.loads((out / index).read_text(encoding="utf-8"))
        except (OSError, ValueError):
            listed = None
        if isinstance(listed, dict):
            for key in ("files", "figures"):
                for n in listed.get(key) or ():
                    if (isinstance(n, str) and n and "/" not in n and os.sep not in n
                            and n not in (".", "..") and (out / n).is_file()):
                        names.add(n)
        if names:  # the file that lists the others first: it says what the folder holds
            found[what] = sorted(names, key=lambda n: (n != index, n))
    return found


def _leftovers(out: Path) -> list[Path]:
    """Temporary files and staging folders that a killed equivsys left in ``out``."""
    from equivsys.io import STAGING_PREFIX, is_leftover

    found = []
    for p in out.iterdir() if out.is_dir() else ():
        if not is_leftover(p.name) or p.is_symlink():
            continue
        if p.is_dir() if p.name.startswith(STAGING_PREFIX) else p.is_file():
            found.append(p)
    return found


def _clear(paths: list[Path]) -> None:
    import shutil

    for p in paths:
        if p.is_dir():
            shutil.rmtree(p, ignore_errors=True)
        else:
            p.unlink(missing_ok=True)


def _check_out(out: Path, overwrite: bool) -> list[Path]:
    """Refuse an output folder (``run --out``, ``identify --out``) that holds a checkpoint,
    or another run's or identify's files unless ``overwrite``; the files to remove (those
    equivsys wrote there, and a killed equivsys's leftovers)."""
    from equivsys.scenarios.runner import CHECKPOINT

    if (out / CHECKPOINT).exists():
        raise UsageError(f"--out {out}: holds the checkpoint of an interrupted run; continue "
                         f"it with 'equivsys run --resume {out}' (a folder with a checkpoint "
                         f"is never replaced: delete {CHECKPOINT} to discard it)")
    found = _own_files(out) if out.is_dir() else {}
    files = list(dict.fromkeys(n for names in found.values() for n in names))
    if files and not overwrite:
        raise UsageError(f"--out {out}: holds {' and '.join(found)} ({', '.join(files[:3])}"
                         f"{', ...' if len(files) > 3 else ''}); pass --overwrite to replace "
                         "it, or choose another folder")
    return [out / n for n in files] + _leftovers(out)



def _stamps(folder: Path) -> dict[Path, int]:
    """Modification time (ns) of every file under ``folder``."""
    return {p: p.stat().st_mtime_ns for p in folder.rglob("*") if p.is_file()}


def _wrote(folder: Path, before: dict[Path, int]) -> str:
    """``wrote DIR: a, b, sub/c``: the files under ``folder`` new or changed since ``before``."""
    now = _stamps(folder)
    names = sorted(str(p.relative_to(folder)) for p, t in now.items()
                   if before.get(p) != t and not p.name.startswith("."))
    return f"wrote {folder}: {', '.join(names) if names else 'no new files'}"
