"""The result store of a sweep: SQLite in the output folder, one row per optimisation.

``DIR/sweep.sqlite`` holds a table ``rows`` keyed by each row's settings hash
(:func:`gaitplan.sweeps.design.row_key`) and a table ``meta`` with the sweep's
identity (robot and varied paths). Each finished batch is committed in one
transaction, so an interrupted sweep loses at most the batches in flight; a
rerun skips every key already stored, and a key is never stored twice. A
store of another identity is refused, never mixed into.

Exports: ``DIR/sweep.csv`` (and ``DIR/sweep.parquet`` when pyarrow is
installed), rows in the design's grid order, columns :func:`csv_columns`.
"""

from __future__ import annotations

import csv
import json
import math
import os
import sqlite3
from collections.abc import Iterable, Sequence
from datetime import datetime, timezone
from pathlib import Path

from gaitplan.exceptions import DesignError, ResultFileError
from gaitplan.fileio import atomic_write
from gaitplan.sweeps.design import Design, Row, RowResult

STORE_NAME = "sweep.sqlite"
#: The columns after the varied paths in the CSV (contract).
RESULT_COLUMNS = (
    "speed",
    "eta",
    "step_length",
    "com_height",
    "msr",
    "feasible",
    "binding",
    "message",
)

_SCHEMA = """
CREATE TABLE IF NOT EXISTS meta (name TEXT PRIMARY KEY, value TEXT NOT NULL);
CREATE TABLE IF NOT EXISTS rows (
    key TEXT PRIMARY KEY,
    settings TEXT NOT NULL,
    step_length REAL,
    com_height REAL,
    msr REAL,
    feasible INTEGER NOT NULL,
    binding TEXT NOT NULL,
    message TEXT NOT NULL,
    n_evaluations INTEGER NOT NULL,
    seconds REAL NOT NULL,
    worker TEXT NOT NULL,
    finished TEXT NOT NULL
);
"""


def _real(x: float) -> float | None:
    return None if math.isnan(x) else float(x)


def _float(x: float | None) -> float:
    return math.nan if x is None else float(x)


class SweepStore:
    """The SQLite store of one sweep identity (use as a context manager).

    A new store (and its folder) is created on the first row stored, so that a
    sweep that fails before any row (a scheduler that does not answer) leaves
    nothing behind.

    Args:
        out_dir: The output folder (created if needed).
        design: The design whose rows go in.

    Raises:
        DesignError: the folder holds a store of another design (robot or varied
            paths differ) or a file that is not a sweep store.
        ResultFileError: the folder cannot be created or written.
    """

    def __init__(self, out_dir: str | os.PathLike[str], design: Design):
        self.out_dir = Path(out_dir)
        self.path = self.out_dir / STORE_NAME
        self.design = design
        identity = json.dumps(design.identity(), sort_keys=True)
        if self.out_dir.exists() and not self.out_dir.is_dir():
            raise ResultFileError(self.out_dir, "exists and is not a folder")
        if self.path.exists():
            stored = self._stored_identity()
            if stored != identity:
                raise DesignError(
                    self.path,
                    f"holds a sweep of another design ({_describe(stored)}), this one is "
                    f"{_describe(identity)}: give another --out, or remove that folder",
                )
        existing = next(p for p in (self.out_dir, *self.out_dir.parents) if p.exists())
        if not os.access(existing, os.W_OK):
            raise ResultFileError(self.out_dir, f"cannot write there ({existing} is read-only)")
        self._identity = identity
        self._db: sqlite3.Connection | None = None
        if self.path.exists():
            self._open()

    def _open(self) -> sqlite3.Connection:
        """The database, created (with its folder) on the first write of a new store."""
        if self._db is not None:
            return self._db
        try:
            self.out_dir.mkdir(parents=True, exist_ok=True)
            db = sqlite3.connect(self.path)
            db.execute("PRAGMA journal_mode=WAL")  # readers see the rows while it runs
            db.execute("PRAGMA synchronous=NORMAL")  # a commit survives a killed process
            with db:
                db.executescript(_SCHEMA)
                db.execute("INSERT OR IGNORE INTO meta VALUES ('identity', ?)", (self._identity,))
                db.execute(
                    "INSERT OR REPLACE INTO meta VALUES ('last_design', ?)", (self.design.source,)
                )
        except (OSError, sqlite3.Error) as exc:
            raise ResultFileError(self.path, f"cannot write the store ({exc})") from None
        self._db = db
        return db

    def _stored_identity(self) -> str:
        try:
            db = sqlite3.connect(f"file:{self.path}?mode=ro", uri=True)
            try:
                row = db.execute("SELECT value FROM meta WHERE name = 'identity'").fetchone()
            finally:
                db.close()
        except sqlite3.Error as exc:
            raise DesignError(self.path, f"not a sweep store ({exc})") from None
        if row is None:
            raise DesignError(self.path, "not a sweep store (no identity)")
        return row[0]

    def __enter__(self) -> SweepStore:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close the database (every committed row stays)."""
        if self._db is not None:
            self._db.close()
            self._db = None

    def done_keys(self) -> set[str]:
        """Keys of every stored row."""
        if self._db is None:
            return set()
        return {k for (k,) in self._db.execute("SELECT key FROM rows")}

    def add(self, rows: Sequence[Row], results: Sequence[RowResult]) -> int:
        """Store finished rows in one transaction; returns how many were new."""
        now = datetime.now(timezone.utc).isoformat(timespec="seconds")
        by_key = {r.key: r for r in rows}
        records = [
            (
                res.key,
                json.dumps(self.design.settings(*_point(by_key[res.key])), sort_keys=True),
                _real(res.step_length),
                _real(res.com_height),
                _real(res.msr),
                int(res.feasible),
                ";".join(res.binding),
                res.message,
                res.n_evaluations,
                res.seconds,
                res.worker,
                now,
            )
            for res in results
        ]
        db = self._open()
        with db:
            before = db.total_changes
            db.executemany(
                "INSERT OR IGNORE INTO rows VALUES (?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?, ?)", records
            )
            return db.total_changes - before

    def results(self, keys: Iterable[str]) -> dict[str, RowResult]:
        """The stored results of ``keys`` (missing keys are left out)."""
        wanted = set(keys)
        out: dict[str, RowResult] = {}
        if self._db is None:
            return out
        query = (
            "SELECT key, step_length, com_height, msr, feasible, binding, message, "
            "n_evaluations, seconds, worker FROM rows"
        )
        for k, s, z, m, f, b, msg, n, sec, w in self._db.execute(query):
            if k in wanted:
                out[k] = RowResult(
                    key=k,
                    step_length=_float(s),
                    com_height=_float(z),
                    msr=_float(m),
                    feasible=bool(f),
                    binding=tuple(b.split(";")) if b else (),
                    message=msg,
                    n_evaluations=int(n),
                    seconds=float(sec),
                    worker=w,
                )
        return out


def _point(row: Row) -> tuple:
    return row.point, row.speed, row.eta


def _describe(identity: str) -> str:
    d = json.loads(identity)
    vary = ", ".join(d.get("vary", [])) or "nothing"
    return f"robot {d.get('robot')!r} varying {vary}"


def csv_columns(design: Design) -> list[str]:
    """One column per varied path (its dotted name as written), then :data:`RESULT_COLUMNS`."""
    return [p.name for p in design.paths] + list(RESULT_COLUMNS)


def table(design: Design, results: dict[str, RowResult]) -> list[dict]:
    """The design's rows that have results, in grid order, as dicts of :func:`csv_columns`."""
    out = []
    for row in design.rows():
        res = results.get(row.key)
        if res is None:
            continue
        d = {p.name: v for p, v in zip(design.paths, row.point, strict=True)}
        d.update(
            speed=row.speed,
            eta=row.eta,
            step_length=res.step_length,
            com_height=res.com_height,
            msr=res.msr,
            feasible=res.feasible,
            binding=";".join(res.binding),
            message=res.message,
        )
        out.append(d)
    return out


def _cell(value: object) -> object:
    if isinstance(value, float) and math.isnan(value):
        return ""
    return value


def write_csv(design: Design, rows: list[dict], path: str | os.PathLike[str]) -> Path:
    """Write the table as CSV (infeasible rows: empty lengths and MSR), atomically."""
    columns = csv_columns(design)

    def write(f):
        w = csv.writer(f)
        w.writerow(columns)
        for r in rows:
            w.writerow([_cell(r[c]) for c in columns])

    return atomic_write(path, write)


def write_parquet(design: Design, rows: list[dict], path: str | os.PathLike[str]) -> Path | None:
    """Write the table as Parquet when pyarrow is installed (None when it is not)."""
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return None
    columns = csv_columns(design)
    arrays = {c: [r[c] for r in rows] for c in columns}
    data = pa.table(arrays)
    return atomic_write(path, lambda f: pq.write_table(data, f), binary=True)
