"""SQLite case store: one row per case keyed by the design hash, committed as it finishes.

WAL journal, one transaction per case: a Ctrl-C or ``kill -9`` loses no finished
case, and ``INSERT OR IGNORE`` on the primary key means no case appears twice. A file
that is not a slides store (corrupt, foreign, another study) is refused, never
overwritten.
"""

from __future__ import annotations

import json
import sqlite3
import time
from pathlib import Path

from slides.errors import StoreError

FORMAT = "slides-case-store"


class StaleStoreError(StoreError):
    code = "E121"


VERSION = 1


class CaseStore:
    def __init__(self, path: str | Path, study: str, model: str | None = None):
        from slides.fingerprint import model_fingerprint

        self.path = Path(path)
        self.study = study
        self.model = model or model_fingerprint()
        existed = self.path.exists() and self.path.stat().st_size > 0
        try:
            self.db = sqlite3.connect(self.path, timeout=30, isolation_level=None)
            if existed:
                self._check()
            else:
                self._create()
            self.db.execute("PRAGMA journal_mode=WAL")
            self.db.execute("PRAGMA synchronous=NORMAL")
        except sqlite3.DatabaseError:
            raise StoreError(
                "not a slides case store (corrupt or foreign file); refusing to overwrite it",
                source=str(self.path),
            ) from None

    def _create(self):
        self.db.executescript(
            """
            CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL);
            CREATE TABLE cases (
                key TEXT PRIMARY KEY,
                seq INTEGER NOT NULL,
                label TEXT NOT NULL,
                status TEXT NOT NULL,
                record TEXT NOT NULL,
                finished REAL NOT NULL
            );
            """
        )
        self.db.executemany(
            "INSERT INTO meta VALUES (?, ?)",
            [
                ("format", FORMAT),
                ("version", str(VERSION)),
                ("study", self.study),
                ("model", self.model),
            ],
        )

    def _check(self):
        try:
            meta = dict(self.db.execute("SELECT key, value FROM meta").fetchall())
        except sqlite3.DatabaseError:
            raise StoreError(
                "not a slides case store (corrupt or foreign file); refusing to overwrite it",
                source=str(self.path),
            ) from None
        if meta.get("format") != FORMAT:
            raise StoreError(
                "foreign SQLite file, not a slides case store; refusing it", source=str(self.path)
            )
        if meta.get("version") != str(VERSION):
            raise StoreError(
                f"store format version {meta.get('version')} is not {VERSION}",
                source=str(self.path),
            )
        if meta.get("study") != self.study:
            raise StoreError(
                f"store belongs to study {meta.get('study')!r}, not {self.study!r}",
                source=str(self.path),
            )
        if meta.get("model") != self.model:
            raise StaleStoreError(
                f"store was computed by another model version ({meta.get('model')} vs "
                f"{self.model}); its cases would be stale: rerun with --fresh to set it aside",
                source=str(self.path),
            )

    def keys(self) -> set[str]:
        return {k for (k,) in self.db.execute("SELECT key FROM cases")}

    def put(self, key: str, record: dict) -> bool:
        """Record one finished case (one transaction). False if it was already there."""
        (seq,) = self.db.execute("SELECT COALESCE(MAX(seq), 0) + 1 FROM cases").fetchone()
        cur = self.db.execute(
            "INSERT OR IGNORE INTO cases VALUES (?, ?, ?, ?, ?, ?)",
            (
                key,
                seq,
                record.get("name", ""),
                record.get("status", "failed"),
                json.dumps(record, sort_keys=True),
                time.time(),
            ),
        )
        return cur.rowcount == 1

    def records(self, keys: set[str] | None = None) -> list[dict]:
        out = []
        for key, rec in self.db.execute("SELECT key, record FROM cases ORDER BY seq"):
            if keys is None or key in keys:
                r = json.loads(rec)
                r["key"] = key
                out.append(r)
        return out

    def __len__(self) -> int:
        return self.db.execute("SELECT COUNT(*) FROM cases").fetchone()[0]

    def close(self):
        self.db.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def set_aside(path: str | Path) -> Path | None:
    """Rename an existing store (and its WAL files) to ``<name>.<time>.bak``; never delete."""
    p = Path(path)
    if not p.exists():
        return None
    stamp = time.strftime("%Y%m%d-%H%M%S")
    dest = p.with_name(f"{p.name}.{stamp}.bak")
    p.rename(dest)
    for ext in ("-wal", "-shm"):
        side = p.with_name(p.name + ext)
        if side.exists():
            side.rename(dest.with_name(dest.name + ext))
    return dest


def open_existing(path: str | Path) -> tuple[str, list[dict]]:
    """(study name, records) of an existing store, read-only."""
    p = Path(path)
    if not p.exists():
        raise StoreError("no case store here", source=str(p))
    try:
        db = sqlite3.connect(f"file:{p}?mode=ro", uri=True)
        meta = dict(db.execute("SELECT key, value FROM meta").fetchall())
        if meta.get("format") != FORMAT:
            raise StoreError("foreign SQLite file, not a slides case store", source=str(p))
        rows = db.execute("SELECT key, record FROM cases ORDER BY seq").fetchall()
        db.close()
    except sqlite3.DatabaseError:
        raise StoreError(
            "not a slides case store (corrupt or foreign file)", source=str(p)
        ) from None
    out = []
    for key, rec in rows:
        r = json.loads(rec)
        r["key"] = key
        out.append(r)
    return meta["study"], out
