"""Writer lock files: an exclusive ``flock`` on ``<store>.<study>.lock``, removed at release.

The kernel drops a flock when its process dies (SIGKILL included), so a stale file never blocks
a resume; a writer that ends normally removes its file. Removing a lock file races with a
process about to lock it, so the holder unlinks the file *while holding* the lock, and an
acquirer that got the lock checks that the file it locked is still the one at the path (same
inode); if not (it locked a file just removed), it retries on the new path.
(POSIX only; advisory, and not meant for network file systems.)
"""
from __future__ import annotations

import fcntl
import json
import os
import socket
import time
from pathlib import Path

from .base import StoreError, StudyLockedError

LOCK_WAIT_S = 1.0  # s, retry window so that a reader's lock probe never refuses a writer
RETRY_S = 0.05  # s


def acquire(path: Path, *, what: str) -> int:
    """The fd of ``path`` locked exclusively, holder info written inside; ``what`` names the study
    in the refusal (StudyLockedError)."""
    deadline = time.monotonic() + LOCK_WAIT_S
    while True:
        try:
            fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise StoreError(f"{path}: cannot create the writer lock file ({exc.strerror})") from None
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            os.close(fd)
            if time.monotonic() < deadline:
                time.sleep(RETRY_S)
                continue
            raise StudyLockedError(
                f"{what} is being written by another process ({_holder(path)}); a second writer is refused: "
                "wait for it to finish or stop it, then re-run to resume") from None
        if _same_file(fd, path):
            break
        os.close(fd)  # locked a file its holder had just removed: lock the one now at the path
    try:  # who holds it, for a refused writer's message (optional: a full disk must not stop the lock)
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                 "since": time.strftime("%Y-%m-%d %H:%M:%S")}).encode())
    except OSError:
        pass
    return fd


def release(path: Path, fd: int) -> None:
    """Remove the lock file (still holding the lock, see the module notes), then unlock."""
    try:
        if _same_file(fd, path):
            os.unlink(path)
    except OSError:  # a read-only folder or a vanished file: the lock itself still goes below
        pass
    fcntl.flock(fd, fcntl.LOCK_UN)
    os.close(fd)


def held_elsewhere(path: Path) -> bool:
    """True while some process holds the lock of ``path`` (probe with a shared lock; creates nothing)."""
    try:
        fd = os.open(path, os.O_RDONLY)
    except OSError:  # no lock file: nobody writes (or we cannot tell)
        return False
    try:
        fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
    except BlockingIOError:
        return True
    finally:
        os.close(fd)  # closing drops a shared lock taken above
    return False


def _same_file(fd: int, path: Path) -> bool:
    try:
        here = os.stat(path)
    except FileNotFoundError:
        return False
    mine = os.fstat(fd)
    return (here.st_dev, here.st_ino) == (mine.st_dev, mine.st_ino)


def _holder(path: Path) -> str:
    try:
        info = json.loads(path.read_text() or "{}")
    except (OSError, ValueError):
        info = {}
    if not info:
        return "holder unknown"
    return f"pid {info.get('pid')} on {info.get('host')}, since {info.get('since')}"
