"""Output folders: made and proven writable before a long job starts, so that a folder that cannot be
written stops the job in its first second instead of losing its results at the end."""
from __future__ import annotations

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
