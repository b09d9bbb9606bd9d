"""Parquet tables that carry a versioned JSON contract in their metadata (study shards,
certified verdicts, design proofs): written atomically, checked on write and on read."""

from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from cagepipe import schemas
from cagepipe.errors import InputFileError
from cagepipe.files import atomic_path


@dataclass(frozen=True)
class TableFormat:
    """One kind of versioned table: its metadata `key`, `version`, schema `contract`, the name
    `what` errors give its content ("certified verdicts") and the `columns` a read requires."""

    key: bytes
    version: int
    contract: str
    what: str
    columns: tuple[str, ...] = ()

    def write(self, path: str | Path, table: pa.Table, **metadata) -> None:
        """Write `table` (atomic) with `metadata`, the version added."""
        metadata = {"version": self.version, **metadata}
        write_table(path, table, key=self.key, metadata=metadata, contract=self.contract)

    def read(self, paths: list[str | Path]) -> pd.DataFrame:
        """One data frame of the files `paths`; a file not of this version, or without one of
        the required columns, is an error naming it."""
        tables = read_tables(
            paths, key=self.key, version=self.version, contract=self.contract, what=self.what
        )
        for p, table in zip(paths, tables, strict=True):
            missing = [c for c in self.columns if c not in table.column_names]
            if missing:
                raise InputFileError(f"{p}: {self.what} lack columns {missing}")
        return concat(tables)


def write_table(
    path: str | Path, table: pa.Table, *, key: bytes, metadata: dict, contract: str
) -> None:
    """Write `table` (atomic) with `metadata` as JSON under `key`, checked against the
    schema `contract` first."""
    schemas.check(metadata, contract, source=f"{contract} metadata of {path}")
    table = table.replace_schema_metadata({key: json.dumps(metadata)})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)


def read_metadata(path: str | Path, *, key: bytes, contract: str, what: str) -> dict:
    """The metadata under `key` of the parquet file `path`, checked against `contract`;
    `what` names the content in errors ("study results")."""
    try:
        raw = pq.read_schema(path).metadata or {}
    except (OSError, pa.ArrowInvalid) as exc:
        raise InputFileError(f"{path}: cannot read {what} ({exc})") from None
    meta = _parsed(path, raw, key=key, contract=contract)
    schemas.check(meta, contract, source=str(path))
    return meta


def read_tables(
    paths: list[str | Path], *, key: bytes, version: int, contract: str, what: str
) -> list[pa.Table]:
    """The tables of `paths`; a file that is not version `version` of `contract` is an error
    naming it, and so is an empty list."""
    tables = []
    for p in paths:
        try:
            table = pq.read_table(p)
        except (OSError, pa.ArrowInvalid) as exc:
            raise InputFileError(f"{p}: cannot read {what} ({exc})") from None
        meta = _parsed(p, table.schema.metadata or {}, key=key, contract=contract)
        if meta.get("version") != version:
            raise InputFileError(f"{p}: not version-{version} {what}")
        schemas.check(meta, contract, source=str(p))
        tables.append(table)
    if not tables:
        raise InputFileError(f"no {what} files given")
    return tables


def concat(tables: list[pa.Table]) -> pd.DataFrame:
    """One data frame of `tables` (empty ones dropped unless all are empty)."""
    frames = [t.to_pandas() for t in tables]
    frames = [f for f in frames if len(f)] or frames[:1]
    return pd.concat(frames, ignore_index=True)


def _parsed(path, raw: dict, *, key: bytes, contract: str) -> dict:
    try:
        meta = json.loads(raw.get(key, b"{}"))
    except ValueError:
        raise InputFileError(f"{path}: {contract} metadata is not valid JSON") from None
    if not isinstance(meta, dict):
        raise InputFileError(f"{path}: {contract} metadata is not a JSON object")
    return meta
