"""What a path holds before the SQLite backend touches it: nothing, an empty file, an SQLite
database (maybe pcopt's), or something else. Only reads (the 100-byte header); never writes.

A file that is not an SQLite database, a directory or a truncated database is refused here
with a :class:`StoreError` naming the path, so that SQLite never sees it (it would report a bare
``DatabaseError``, or a writer would turn an empty-looking path into a new database).
"""
from __future__ import annotations

import enum
import os
from pathlib import Path

from .base import StoreError

SQLITE_MAGIC = b"SQLite format 3\x00"
HEADER_BYTES = 100
WAL_FORMAT = 2  # header bytes 18-19 (write / read format version): 2 = WAL, 1 = rollback journal


class Contents(enum.Enum):
    MISSING = "missing"
    EMPTY = "empty"
    SQLITE = "sqlite"  # an SQLite database (pcopt's or not: see SQLiteStore)


def wal_path(path: Path) -> Path:
    return path.with_name(path.name + "-wal")


def inspect(path: Path) -> tuple[Contents, bool]:
    """What ``path`` holds, and whether the database's header says WAL mode.
    Raises StoreError for a directory, an unreadable file, a non-SQLite file or a truncated one."""
    try:
        info = path.stat()
    except FileNotFoundError:
        return Contents.MISSING, False
    except OSError as exc:
        raise StoreError(f"{path}: cannot read ({exc.strerror})") from None
    if path.is_dir():
        raise StoreError(f"{path}: is a directory, not a store file")
    if not path.is_file():
        raise StoreError(f"{path}: is not a regular file, not a store file")
    try:
        with open(path, "rb") as fh:
            header = fh.read(HEADER_BYTES)
    except OSError as exc:
        raise StoreError(f"{path}: cannot read ({exc.strerror})") from None
    if not header:
        return Contents.EMPTY, False
    if len(header) < HEADER_BYTES or not header.startswith(SQLITE_MAGIC):
        raise StoreError(f"{path}: not a pcopt store (not an SQLite database)")
    page_size = int.from_bytes(header[16:18], "big")
    page_size = 65536 if page_size == 1 else page_size
    pages = int.from_bytes(header[28:32], "big")
    size_valid = header[24:28] == header[92:96] and pages > 0  # the in-header size is valid (SQLite file format)
    if size_valid and pages * page_size > info.st_size and not wal_path(path).exists():
        raise StoreError(f"{path}: not a readable pcopt store (truncated or damaged: its header declares "
                         f"{pages * page_size} bytes, the file has {info.st_size})")
    return Contents.SQLITE, header[18] == WAL_FORMAT


def check_writable(path: Path, contents: Contents) -> None:
    """Refuse a store a writer cannot write (a read-only file, or a folder where the store and
    its journal files cannot be created). Root passes these checks: SQLite then reports it."""
    folder = path.parent
    if contents is not Contents.MISSING and not os.access(path, os.W_OK):
        raise StoreError(f"{path}: the store file is read-only (no write permission)")
    if folder.exists() and not os.access(folder, os.W_OK | os.X_OK):
        raise StoreError(f"{path}: its folder {folder} is read-only; the store, its journal and lock files are "
                         "written there")
