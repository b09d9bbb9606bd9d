"""Files that cross a stage boundary: atomic writes, outputs committed together, checked reads.

Every writer goes through `atomic_path`. Outside an `output_set`, the temporary file is renamed
onto its target when the block ends. Inside one (every CLI verb runs in one), the renames wait
until the whole set is complete and then happen together with SIGINT/SIGTERM held, so a verb
leaves either all of its old outputs or all of its new ones, never a mix and never a `.part`.
"""

from __future__ import annotations

import contextlib
import contextvars
import json
import os
import signal
import tempfile
import threading
from collections.abc import Collection, Iterator
from dataclasses import dataclass, field
from pathlib import Path

from cagepipe.errors import InputFileError, OutputError

_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextlib.contextmanager
def signals_deferred() -> Iterator[None]:
    """Hold SIGINT and SIGTERM until the block ends, so a step that must not be cut in half
    (renames that commit outputs, a library object's constructor) completes first.

    Python runs signal handlers in the main thread whichever thread the kernel picked (Rerun
    and numba start threads), so the handlers are swapped for one that notes the signal, and
    a noted signal is raised again, to the restored handler, when the block ends. Outside the
    main thread, where handlers cannot be set, the block runs as it is.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    noted: list[int] = []
    previous = {s: signal.signal(s, lambda signum, _frame: noted.append(signum)) for s in _SIGNALS}
    try:
        yield
    finally:
        for s, handler in previous.items():
            signal.signal(s, signal.SIG_DFL if handler is None else handler)
        for s in dict.fromkeys(noted):
            signal.raise_signal(s)


@dataclass
class OutputSet:
    """Outputs staged by one verb: (temporary, target) pairs and folders it owns whole."""

    staged: list[tuple[Path, Path]] = field(default_factory=list)
    folders: list[tuple[Path, frozenset[str] | None]] = field(default_factory=list)
    made: list[Path] = field(default_factory=list)

    def own_folder(self, folder: str | Path, names: Collection[str] | None = None) -> None:
        """Declare that `folder` holds this verb's outputs only: at commit, files in it that
        this verb did not write (left by an earlier run) are removed; with `names`, only
        files of those names (the verb's possible outputs), so nothing else is touched."""
        self.folders.append((Path(folder), None if names is None else frozenset(names)))

    def _commit(self) -> None:
        targets = {target.resolve() for _, target in self.staged}
        with signals_deferred():
            for tmp, target in self.staged:
                os.replace(tmp, target)
            for folder, names in self.folders:
                for stale in folder.iterdir() if folder.is_dir() else ():
                    if names is not None and stale.name not in names:
                        continue
                    if stale.is_file() and stale.resolve() not in targets:
                        stale.unlink()

    def _discard(self) -> None:
        for tmp, _ in self.staged:
            tmp.unlink(missing_ok=True)
        _remove_empty(self.made)


def _remove_empty(folders: list[Path]) -> None:
    """Remove the folders a failed write created, deepest first, where they are still empty."""
    for folder in sorted(folders, key=lambda p: len(p.parts), reverse=True):
        with contextlib.suppress(OSError):
            folder.rmdir()


_ACTIVE: contextvars.ContextVar[OutputSet | None] = contextvars.ContextVar("outputs", default=None)


@contextlib.contextmanager
def output_set() -> Iterator[OutputSet]:
    """Stage every `atomic_path` written in the block; commit them together if it succeeds,
    discard them all if it raises (any exception, KeyboardInterrupt and SIGTERM included)."""
    outputs = OutputSet()
    token = _ACTIVE.set(outputs)
    try:
        yield outputs
    except BaseException:
        outputs._discard()
        raise
    finally:
        _ACTIVE.reset(token)
    try:
        outputs._commit()
    except BaseException:
        outputs._discard()
        raise


def current_output_set() -> OutputSet | None:
    """The `output_set` the calling verb runs in (None outside one)."""
    return _ACTIVE.get()


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside `path`; it replaces `path` only if the block succeeds
    (and, inside an `output_set`, only when the whole set succeeds).

    A failed block leaves neither a partial `path` nor the temporary file behind.
    """
    path = Path(path)
    if path.is_dir():
        raise OutputError(f"{path}: is a folder; give the output's file name")
    made = [p for p in (path.parent, *path.parent.parents) if not p.exists()]
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
    except OSError as exc:
        _remove_empty(made)
        raise OutputError(f"{path}: cannot write here ({exc.strerror or exc})") from None
    os.close(fd)
    tmp_path = Path(tmp)
    outputs = _ACTIVE.get()
    if outputs is not None:
        outputs.made.extend(made)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
    except OSError as exc:
        tmp_path.unlink(missing_ok=True)
        _remove_empty(made)
        if str(tmp_path) in (str(exc.filename), str(exc.filename2)):
            raise OutputError(f"{path}: cannot write ({exc.strerror or exc})") from None
        raise
    except BaseException:
        tmp_path.unlink(missing_ok=True)
        _remove_empty(made)
        raise
    if outputs is None:
        try:
            os.replace(tmp_path, path)
        finally:
            tmp_path.unlink(missing_ok=True)
    else:
        outputs.staged.append((tmp_path, path))


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_text(path: str | Path, text: str) -> None:
    """Write `text` to `path` atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_json(path: str | Path, obj: object) -> None:
    """Write `obj` as indented JSON to `path` atomically; NaN and infinity are refused."""
    try:
        text = json.dumps(obj, indent=2, allow_nan=False)
    except ValueError as exc:
        raise OutputError(f"{path}: refusing to write a non-finite number ({exc})") from None
    write_text(path, text + "\n")


def read_text(path: str | Path) -> str:
    """Read a UTF-8 text file; a missing, unreadable or undecodable file is one InputFileError."""
    path = Path(path)
    try:
        return path.read_text(encoding="utf-8")
    except UnicodeDecodeError as exc:
        raise InputFileError(f"{path}: not UTF-8 text (byte {exc.start})") from None
    except OSError as exc:
        raise InputFileError(f"{path}: cannot read ({exc.strerror})") from None


def read_json(path: str | Path) -> object:
    """Read a JSON file; a missing, unreadable or malformed file is one InputFileError."""
    text = read_text(path)
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputFileError(f"{path}: not valid JSON ({exc.msg} at line {exc.lineno})") from None
    except RecursionError:
        raise InputFileError(f"{path}: JSON nested too deeply") from None
