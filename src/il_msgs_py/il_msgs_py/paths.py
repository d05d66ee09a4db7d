"""Paths: output folders made and proven writable before a long job starts, so that a folder that cannot be
written stops the job in its first second instead of losing its results at the end; and files and folders
as metrics and weights' meta record them, the same wherever the checkout or the install lies."""
from __future__ import annotations

import hashlib
import tempfile
from pathlib import Path


def writable_folder(path) -> Path:
    """Create the folder `path` (and its parents) and write a probe file into it (removed at once); an
    OSError, with its reason, when either fails."""
    path = Path(path)
    path.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryFile(dir=path):
        pass
    return path


def shown(path) -> str:
    """A file or folder as a record names it: inside a Python package as '<package>/<path inside it>' (the
    same in a source checkout, a pip install and a colcon install), else relative to the current folder when
    it lies under it, else absolute. A training run with the same seed then records the same text, so writes
    the same metrics and weights, byte for byte, in any checkout."""
    p = Path(path).resolve()
    package = next((d for d in p.parents if (d / '__init__.py').is_file()), None)
    if package is not None:
        while (package.parent / '__init__.py').is_file():
            package = package.parent
        return (Path(package.name) / p.relative_to(package)).as_posix()
    cwd = Path.cwd().resolve()
    return p.relative_to(cwd).as_posix() if p.is_relative_to(cwd) else str(p)


def fingerprint(path) -> str:
    """A file as shown(), with the start of its sha256: which weights a training run was built on."""
    return f'{shown(path)} (sha256 {hashlib.sha256(Path(path).read_bytes()).hexdigest()[:12]})'


def fingerprints(files: dict) -> dict:
    """name -> fingerprint() of its file, or 'missing' where there is none."""
    return {name: fingerprint(file) if Path(file).is_file() else 'missing' for name, file in files.items()}
