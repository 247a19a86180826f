"""Output paths of the command line, checked while the arguments are parsed (before any work):
a folder or a file to write, its kind, that nothing on its way is a file, that it can be
written, and that a folder holds no other command's output (docs/input-checks.md)."""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path
from typing import Any, Callable, Sequence

from .args import CliError

#: The files a figure option (``--plot``) writes, by suffix (matplotlib picks the format).
FIGURE_SUFFIXES = (".png", ".pdf", ".svg")
#: What each command's output folder holds that no other command's does: kind -> names in it.
#: (A comparison's cases and an ML study's datasets are campaign folders one level down.)
FOLDER_KINDS: dict[str, tuple[str, ...]] = {
    "campaign": ("spec.json",),
    "compare": ("experiment.json", "compare.json"),
    "ml-study": ("metrics.json", "ds1", "train"),
    "simulate": ("simulation.csv", "simulation.png"),
    "well show": ("well_path.png", "normal_force.png"),
    "well sample": ("index.json",),
    "log": ("friction_log.csv", "friction_log.json"),
}
#: Kinds that make a whole folder of their own (a campaign's runs/, a study's datasets): a
#: folder that holds anything else is refused, not filled.
WHOLE_FOLDER_KINDS = ("campaign", "compare", "ml-study")



def _refuse(message: str) -> Any:
    raise argparse.ArgumentTypeError(message)


def _writable_place(p: Path, text: str) -> None:
    """Refuse ``p`` when something on its way is a file, or the nearest folder that exists
    cannot be written (tried with a temporary file: permissions, a read-only mount, /proc)."""
    for up in [p, *p.parents]:
        if up.exists() and not up.is_dir():
            if up != p:
                _refuse(f"{text}: {up} is a file, so nothing can be written under it")
            return
        if up.is_dir():
            try:
                fd, probe = tempfile.mkstemp(dir=up, prefix=".write-check-")
            except OSError as exc:
                _refuse(f"{text}: cannot write into {up} ({exc.strerror or exc})")
            os.close(fd)
            os.unlink(probe)
            return


def folder_kind(p: Path) -> tuple[str, str] | None:
    """(kind, the name that shows it) of an existing output folder (:data:`FOLDER_KINDS`), or
    None when it holds none of them."""
    for kind, names in FOLDER_KINDS.items():
        for name in names:
            if (p / name).exists():
                return kind, name
    return None


def output_dir(kind: str) -> Callable[[str], Path]:
    """A type: the output folder of command ``kind`` (:data:`FOLDER_KINDS`), checked before any
    work: a name, not a file, nothing on its way a file, writable, not another command's
    folder; for :data:`WHOLE_FOLDER_KINDS` new, empty or one of its own."""
    def parse(text: str) -> Path:
        if not text.strip():
            _refuse(f"expected a folder, got {text!r}")
        p = Path(text)
        if p.exists() and not p.is_dir():
            _refuse(f"{text} is a file, not a folder")
        _writable_place(p, text)
        found = folder_kind(p) if p.is_dir() else None
        if found is not None and found[0] != kind:
            _refuse(f"{text} holds the output of {found[0]} ({found[1]}): {kind} needs a "
                    "folder of its own; give another")
        if found is None and kind in WHOLE_FOLDER_KINDS and p.is_dir() and any(p.iterdir()):
            shown = ", ".join(sorted(x.name for x in p.iterdir())[:3])
            _refuse(f"{text} holds other files ({shown}, ...) and no {kind}: {kind} makes a "
                    "folder of its own; give a new or empty one")
        return p

    parse.__name__ = f"{kind} folder"
    return parse


def output_file(suffixes: Sequence[str], what: str) -> Callable[[str], Path]:
    """A type: a file to write, ending in one of ``suffixes`` (``what`` names the kind), checked
    before any work: not a folder, nothing on its way a file, writable."""
    def parse(text: str) -> Path:
        if not text.strip():
            _refuse(f"expected a file name, got {text!r}")
        p = Path(text)
        example = f"{p.name or 'out'}{suffixes[0]}"
        if p.is_dir() or text.endswith(("/", os.sep)):
            _refuse(f"{text} is a folder: give the name of the file to write ({what}), e.g. "
                    f"{Path(text) / ('out' + suffixes[0])}")
        if p.suffix.lower() not in suffixes:
            _refuse(f"{text}: {what} is written as {' or '.join(suffixes)}; name it e.g. "
                    f"{p.with_name(example) if p.suffix == '' else p.with_suffix(suffixes[0])}")
        _writable_place(p, text)
        if p.exists() and not os.access(p, os.W_OK):
            _refuse(f"{text}: the file exists and cannot be written")
        return p

    parse.__name__ = what
    return parse


def check_output_dir(p: Path, kind: str, flag: str = "--out") -> Path:
    """:func:`output_dir`'s checks on a path a command makes itself (a default), as a
    :class:`CliError`."""
    try:
        return output_dir(kind)(str(p))
    except argparse.ArgumentTypeError as exc:
        raise CliError(f"{flag}: {exc}") from None


__all__ = ["FIGURE_SUFFIXES", "FOLDER_KINDS", "WHOLE_FOLDER_KINDS", "check_output_dir",
           "folder_kind", "output_dir", "output_file"]
