"""SQLite backend: one file, WAL journal, a schema version table, one transaction per write.

The writer lock of a study is an exclusive ``flock`` on ``<store>.<study>.lock`` (holder pid,
host and start time written inside for the refusal message). The kernel drops the lock when
its process dies, SIGKILL included, so a stale lock cannot block a resume. (POSIX only; the
lock is advisory and, like SQLite itself, is not meant for network file systems.)
"""
from __future__ import annotations

import contextlib
import fcntl
import json
import os
import re
import socket
import sqlite3
import time
from pathlib import Path
from typing import Iterator

from ..evaluation import Evaluation
from . import codec
from .base import Link, StoreError, Store, StudyEvaluation, StudyLockedError, StudyRecord

SCHEMA_VERSION = 1
LOCK_WAIT_S = 1.0  # s, retry window so that a reader's lock probe never refuses a writer

SCHEMA = """
CREATE TABLE schema_version (version INTEGER NOT NULL);
CREATE TABLE studies (
    name TEXT PRIMARY KEY, problem TEXT NOT NULL, problem_id TEXT NOT NULL, driver TEXT NOT NULL,
    spec_json TEXT NOT NULL, spec_text TEXT NOT NULL, spec_hash TEXT NOT NULL, meta_json TEXT NOT NULL,
    status TEXT NOT NULL, elapsed_s REAL NOT NULL, created REAL NOT NULL, updated REAL NOT NULL);
CREATE TABLE evaluations (
    key TEXT PRIMARY KEY, problem TEXT NOT NULL, problem_id TEXT NOT NULL, x TEXT NOT NULL,
    objectives TEXT NOT NULL, constraints TEXT NOT NULL, metrics TEXT NOT NULL, status TEXT NOT NULL,
    error TEXT, wall_s REAL NOT NULL, created REAL NOT NULL);
CREATE INDEX evaluations_by_problem ON evaluations (problem_id);
CREATE TABLE study_evaluations (
    seq INTEGER PRIMARY KEY AUTOINCREMENT,
    study TEXT NOT NULL REFERENCES studies (name), key TEXT NOT NULL REFERENCES evaluations (key),
    driver TEXT NOT NULL, generation INTEGER NOT NULL, cached INTEGER NOT NULL, created REAL NOT NULL,
    UNIQUE (study, key));
CREATE TABLE checkpoints (
    study TEXT PRIMARY KEY REFERENCES studies (name), round INTEGER NOT NULL, state BLOB NOT NULL,
    created REAL NOT NULL);
"""
_EVAL_COLUMNS = "key, x, objectives, constraints, metrics, status, error, wall_s"
_STUDY_COLUMNS = ("name, problem, problem_id, driver, spec_json, spec_text, spec_hash, meta_json, status, "
                  "elapsed_s, created, updated")


class SQLiteStore(Store):
    """A store in one SQLite file at ``path`` (created unless ``create=False``)."""

    def __init__(self, path: str | os.PathLike, *, create: bool = True):
        super().__init__()
        self.path = Path(path)
        self.location = str(self.path)
        if not self.path.exists():
            if not create:
                raise StoreError(f"no store at {self.path}")
            self.path.parent.mkdir(parents=True, exist_ok=True)
        self._db = sqlite3.connect(self.path, timeout=60.0, isolation_level=None)
        self._db.execute("PRAGMA journal_mode=WAL")
        self._db.execute("PRAGMA synchronous=NORMAL")
        self._db.execute("PRAGMA foreign_keys=ON")
        self._init_schema()

    def _init_schema(self) -> None:
        with self._transaction() as db:
            exists = db.execute("SELECT 1 FROM sqlite_master WHERE name = 'schema_version'").fetchone()
            if not exists:
                for statement in filter(str.strip, SCHEMA.split(";")):
                    db.execute(statement)
                db.execute("INSERT INTO schema_version VALUES (?)", (SCHEMA_VERSION,))
                return
            (version,) = db.execute("SELECT version FROM schema_version").fetchone()
        if version > SCHEMA_VERSION:
            raise StoreError(f"{self.path} has schema version {version}; this pcopt reads up to {SCHEMA_VERSION} "
                             "(upgrade pcopt)")

    @contextlib.contextmanager
    def _transaction(self) -> Iterator[sqlite3.Connection]:
        self._db.execute("BEGIN IMMEDIATE")
        try:
            yield self._db
        except BaseException:
            self._db.execute("ROLLBACK")
            raise
        self._db.execute("COMMIT")

    # -- studies ---------------------------------------------------------------------------
    def _insert_study(self, record: StudyRecord) -> None:
        with self._transaction() as db:
            db.execute(f"INSERT INTO studies ({_STUDY_COLUMNS}) VALUES ({', '.join('?' * 12)})",
                       (record.name, record.problem, record.problem_id, record.driver, codec.dumps(record.spec),
                        record.spec_text, record.spec_hash, codec.study_meta(record), record.status,
                        record.elapsed_s, record.created, record.updated))

    def _studies_where(self, where: str, args: tuple) -> list[StudyRecord]:
        rows = self._db.execute(f"SELECT {_STUDY_COLUMNS} FROM studies {where} ORDER BY created, name", args)
        names = [c.strip() for c in _STUDY_COLUMNS.split(",")]
        return [codec.study_from_columns(**dict(zip(names, row))) for row in rows]

    def _study(self, name: str) -> StudyRecord | None:
        found = self._studies_where("WHERE name = ?", (name,))
        return found[0] if found else None

    def _studies(self) -> list[StudyRecord]:
        return self._studies_where("", ())

    def _set_status(self, name: str, status: str, elapsed_s: float, now: float) -> None:
        with self._transaction() as db:
            db.execute("UPDATE studies SET status = ?, elapsed_s = ?, updated = ? WHERE name = ?",
                       (status, elapsed_s, now, name))

    # -- evaluations -----------------------------------------------------------------------
    def _put(self, evaluation: Evaluation, problem: str, problem_id: str, link: Link | None, now: float) -> bool:
        cols = codec.evaluation_columns(evaluation)
        try:
            return self._put_columns(cols, problem, problem_id, link, now)
        except sqlite3.IntegrityError as exc:
            raise StoreError(f"cannot link to study {link.study!r} ({exc})") from None

    def _put_columns(self, cols: dict, problem: str, problem_id: str, link: Link | None, now: float) -> bool:
        with self._transaction() as db:
            new = db.execute(
                "INSERT OR IGNORE INTO evaluations (key, problem, problem_id, x, objectives, constraints, metrics, "
                "status, error, wall_s, created) VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)",
                (cols["key"], problem, problem_id, cols["x"], cols["objectives"], cols["constraints"],
                 cols["metrics"], cols["status"], cols["error"], cols["wall_s"], now)).rowcount == 1
            if link is not None:
                self._insert_links(db, [cols["key"]], link, now)
        return new

    @staticmethod
    def _insert_links(db: sqlite3.Connection, keys: list[str], link: Link, now: float) -> None:
        db.executemany("INSERT OR IGNORE INTO study_evaluations (study, key, driver, generation, cached, created) "
                       "VALUES (?, ?, ?, ?, ?, ?)",
                       [(link.study, k, link.driver, link.generation, int(link.cached), now) for k in keys])

    def _link(self, keys: list[str], link: Link, now: float) -> None:
        if keys:
            try:
                with self._transaction() as db:
                    self._insert_links(db, keys, link, now)
            except sqlite3.IntegrityError as exc:
                raise StoreError(f"cannot link evaluations that are not stored ({exc})") from None

    def _get_many(self, keys: list[str]) -> dict[str, Evaluation]:
        found: dict[str, Evaluation] = {}
        for start in range(0, len(keys), 500):
            chunk = keys[start:start + 500]
            rows = self._db.execute(f"SELECT {_EVAL_COLUMNS} FROM evaluations WHERE key IN "
                                    f"({', '.join('?' * len(chunk))})", chunk)
            for row in rows:
                found[row[0]] = codec.evaluation_from_columns(*row)
        return found

    def _study_evaluations(self, name: str) -> list[StudyEvaluation]:
        cols = ", ".join(f"e.{c.strip()}" for c in _EVAL_COLUMNS.split(","))
        rows = self._db.execute(f"SELECT {cols}, l.generation, l.driver, l.cached, l.seq FROM study_evaluations l "
                                "JOIN evaluations e ON e.key = l.key WHERE l.study = ? ORDER BY l.seq", (name,))
        return [StudyEvaluation(evaluation=codec.evaluation_from_columns(*row[:8]), generation=row[8],
                                driver=row[9], cached=bool(row[10]), seq=row[11]) for row in rows]

    def _problem_evaluations(self, problem_id: str) -> list[Evaluation]:
        rows = self._db.execute(f"SELECT {_EVAL_COLUMNS} FROM evaluations WHERE problem_id = ? "
                                "ORDER BY created, rowid", (problem_id,))
        return [codec.evaluation_from_columns(*row) for row in rows]

    # -- checkpoints -----------------------------------------------------------------------
    def _save_checkpoint(self, study: str, round: int, blob: bytes, now: float) -> None:
        with self._transaction() as db:
            db.execute("INSERT OR REPLACE INTO checkpoints (study, round, state, created) VALUES (?, ?, ?, ?)",
                       (study, round, blob, now))

    def _load_checkpoint(self, study: str) -> tuple[int, bytes, float] | None:
        return self._db.execute("SELECT round, state, created FROM checkpoints WHERE study = ?", (study,)).fetchone()

    # -- writer lock -----------------------------------------------------------------------
    def lock_path(self, study: str) -> Path:
        safe = re.sub(r"[^A-Za-z0-9_.-]", "_", study)[:80]
        return self.path.with_name(f"{self.path.name}.{safe}.lock")

    def _acquire(self, study: str) -> int:
        path = self.lock_path(study)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        deadline = time.monotonic() + LOCK_WAIT_S
        while True:
            try:
                fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                break
            except BlockingIOError:
                if time.monotonic() < deadline:
                    time.sleep(0.05)
                    continue
                holder = _read_holder(path)
                os.close(fd)
                raise StudyLockedError(
                    f"study {study!r} in {self.path} is being written by another process ({holder}); "
                    "a second writer is refused: wait for it to finish or stop it, then re-run to resume") from None
        os.ftruncate(fd, 0)
        os.write(fd, json.dumps({"pid": os.getpid(), "host": socket.gethostname(),
                                 "since": time.strftime("%Y-%m-%d %H:%M:%S")}).encode())
        return fd

    def _release(self, study: str, handle: int) -> None:
        os.ftruncate(handle, 0)
        fcntl.flock(handle, fcntl.LOCK_UN)
        os.close(handle)

    def _probe(self, study: str) -> bool:
        try:
            fd = os.open(self.lock_path(study), os.O_RDONLY)
        except FileNotFoundError:
            return False
        try:
            fcntl.flock(fd, fcntl.LOCK_SH | fcntl.LOCK_NB)
        except BlockingIOError:
            return True
        finally:
            os.close(fd)  # closing drops a shared lock taken above
        return False

    def _close(self) -> None:
        self._db.close()


def _read_holder(path: Path) -> str:
    try:
        info = json.loads(path.read_text() or "{}")
    except (OSError, ValueError):
        info = {}
    if not info:
        return "holder unknown"
    return f"pid {info.get('pid')} on {info.get('host')}, since {info.get('since')}"
