"""Fast DDS shared-memory files that no process uses any more, and their removal.

A Fast DDS participant keeps each of its shared-memory segments (/dev/shm/fastrtps_<16 hex>) and each port it
listens on (fastrtps_port<N>) with a lock file beside it (`_el`) on which it holds an exclusive flock while
it lives. A process that dies without closing its participant (the fault tests SIGKILL nodes on purpose)
leaves them behind; nothing else removes them (Fast DDS's `fastdds shm clean` applies the same rule, but
the PyPI wheels do not ship it). A lock file that can be locked is nobody's; only files some seconds old
are looked at, so that one a starting process has just made and not yet locked is left alone, and the test
session removes only those made while it ran.
"""
import fcntl
import os
import re
import time
from pathlib import Path

SHM = Path('/dev/shm')
_LOCK = re.compile(r'^fastrtps_(?:[0-9a-f]{16}|port\d+)_el$')
MIN_AGE_S = 5.0


def _unused(lock: Path) -> bool:
    try:
        with open(lock, 'ab') as f:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        return True
    except OSError:
        return False


def remove_unused(directory: Path = SHM, since: float = 0.0, min_age_s: float = MIN_AGE_S) -> list[str]:
    """Remove every segment or port whose lock file was made after `since` (a time.time()), at least
    min_age_s ago, and is held by no process: the lock file, the segment, and a port's semaphore. Returns
    the names of the lock files removed."""
    removed = []
    now = time.time()
    for name in sorted(os.listdir(directory)):
        lock = directory / name
        try:
            made = lock.stat().st_mtime
        except OSError:
            continue
        if not (_LOCK.match(name) and since <= made <= now - min_age_s and _unused(lock)):
            continue
        base = name[:-len('_el')]
        for path in (directory / base, directory / f'sem.{base}_mutex', lock):
            try:
                path.unlink()
            except FileNotFoundError:
                pass
        removed.append(name)
    return removed
