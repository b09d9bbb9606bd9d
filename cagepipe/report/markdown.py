"""Markdown pieces of the result pages: tables, percentages, CSV inputs that name themselves
when they are unreadable."""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from pathlib import Path

import pandas as pd

from cagepipe.errors import InputFileError


def _cell(value: object) -> str:
    if value is None or (isinstance(value, float) and math.isnan(value)):
        return "–"
    return str(value).replace("|", "\\|").replace("\n", " ")


def table(rows: Iterable[Sequence[object]], header: Sequence[str]) -> list[str]:
    """A Markdown table; None and NaN cells show as '–', '|' in a cell is escaped."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(_cell(v) for v in row) + " |" for row in rows]
    return lines


def pct(rate: float, low: float | None = None, high: float | None = None, *, digits=1) -> str:
    """'93.1 %' or '93.1 % [91.2, 94.7]' from fractions; NaN gives '–'."""
    if rate is None or math.isnan(rate):
        return "–"
    text = f"{100 * rate:.{digits}f} %"
    if low is not None and high is not None and not (math.isnan(low) or math.isnan(high)):
        text += f" [{100 * low:.{digits}f}, {100 * high:.{digits}f}]"
    return text


def read_csv(path: Path) -> pd.DataFrame:
    """The CSV at `path`; unreadable: InputFileError naming it."""
    try:
        return pd.read_csv(path)
    except (OSError, ValueError) as exc:
        raise InputFileError(f"{path}: cannot read as CSV ({exc})") from None


def need(df: pd.DataFrame, columns: Sequence[str], path: Path) -> pd.DataFrame:
    """`df` when it has `columns`, else InputFileError naming `path` and the missing ones."""
    missing = [c for c in columns if c not in df.columns]
    if missing:
        raise InputFileError(f"{path}: missing columns {', '.join(missing)}")
    return df
