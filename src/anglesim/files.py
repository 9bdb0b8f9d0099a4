"""Reading and writing files the same way everywhere: TOML in, atomic writes out.

Every writer goes through a temporary file in the target's folder and a rename, so a
crash or a full disk never leaves a half-written file that looks whole: the file is
either the new one or the one it replaces. Files are made with the user's umask, like
any other file they create. A write that fails raises :class:`OutputError` naming the
file; an output folder is checked (:func:`prepare_output`) before any work starts.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
import threading
import tomllib
from pathlib import Path
from typing import Any, Iterator, Mapping


class OutputError(RuntimeError):
    """A file could not be written (a full disk, say); the message names it.

    Attributes
    ----------
    path : Path
        The file that was being written.
    reason : str
        Why not (the system's words: "No space left on device").
    """

    def __init__(self, path: str | Path, reason: str):
        super().__init__(f"{path}: cannot be written ({reason})")
        self.path = Path(path)
        self.reason = reason


class OutputFolderError(ValueError):
    """The output folder asked for is not one that can be written: bad input."""


def read_toml(path: str | Path, error: type[Exception] = ValueError, what: str = "file") -> dict[str, Any]:
    """A TOML file as a dict; a missing, unreadable or malformed file raises ``error``
    naming it and what was wrong."""
    path = Path(path)
    try:
        with path.open("rb") as f:
            return tomllib.load(f)
    except FileNotFoundError:
        raise error(f"{path}: no such {what}") from None
    except IsADirectoryError:
        raise error(f"{path}: a folder, not a {what}") from None
    except PermissionError:
        raise error(f"{path}: the {what} cannot be read (permission denied)") from None
    except UnicodeDecodeError as exc:
        raise error(f"{path}: the {what} is not UTF-8 text (byte {exc.start}); TOML files are UTF-8") from None
    except tomllib.TOMLDecodeError as exc:
        raise error(f"{path}: not valid TOML ({exc})") from None
    except OSError as exc:
        raise error(f"{path}: the {what} cannot be read ({exc.strerror or exc})") from None


_UMASK_LOCK = threading.Lock()


def _file_mode() -> int:
    """``0o666`` less the process's umask: the mode ``open()`` would give a new file."""
    with _UMASK_LOCK:  # reading the umask means setting it; keep other threads out meanwhile
        mask = os.umask(0o022)
        os.umask(mask)
    return 0o666 & ~mask


def _failed(path: Path, exc: OSError) -> OutputError:
    return OutputError(path, exc.strerror or str(exc))


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside ``path`` to write to (by any library); renamed onto
    ``path`` when the block ends, removed if it fails. A failure raises
    :class:`OutputError` naming ``path``."""
    path = Path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, name = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=f".tmp{path.suffix}", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        raise _failed(path, exc) from None
    tmp = Path(name)
    try:
        yield tmp
        os.chmod(tmp, _file_mode())
        os.replace(tmp, path)
    except OSError as exc:
        tmp.unlink(missing_ok=True)
        raise _failed(path, exc) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _write_temporary(path: Path, data: bytes) -> Path:
    """``data`` in a synced temporary file beside ``path``, with the user's mode."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise _failed(path, exc) from None
    try:
        with os.fdopen(fd, "wb") as f:
            os.fchmod(f.fileno(), _file_mode())
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise _failed(path, exc) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise
    return Path(tmp)


def atomic_write_many(files: Mapping[str | Path, bytes | str]) -> list[Path]:
    """Write several files all or none: each to a temporary file first, then all renamed.

    A full disk fails while writing the temporaries, before any target is touched (a
    rename needs no space), so files that belong together (a fit's ``fit.json`` and
    ``parameters.toml``) are never left one new and one missing. Text is UTF-8.
    """
    done: list[tuple[Path, Path]] = []
    try:
        for path, data in files.items():
            path = Path(path)
            done.append((path, _write_temporary(path, data.encode("utf-8") if isinstance(data, str) else data)))
        for path, tmp in done:
            try:
                os.replace(tmp, path)
            except OSError as exc:
                raise _failed(path, exc) from None
    finally:
        for _, tmp in done:
            tmp.unlink(missing_ok=True)
    return [p for p, _ in done]


def atomic_write_bytes(path: str | Path, data: bytes) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename."""
    return atomic_write_many({path: data})[0]


def atomic_write_text(path: str | Path, text: str) -> Path:
    """:func:`atomic_write_bytes` for text (UTF-8)."""
    return atomic_write_bytes(path, text.encode("utf-8"))


def prepare_output(folder: str | Path, option: str = "--out") -> Path:
    """Create the output folder ``folder`` and prove it writable, before any work starts.

    Raises
    ------
    OutputFolderError
        ``folder`` is a file, lies under a file, or cannot be created or written; the
        message names it (and ``option``, the setting that chose it).
    """
    folder = Path(folder)
    where = f"{folder} ({option})" if option else str(folder)
    if folder.exists() and not folder.is_dir():
        raise OutputFolderError(f"{where}: a file, not a folder: choose another output folder")
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise OutputFolderError(f"{where}: cannot be made, a part of the path is a file") from None
    except OSError as exc:
        raise OutputFolderError(f"{where}: cannot be made ({exc.strerror or exc})") from None
    try:
        fd, probe = tempfile.mkstemp(prefix=".anglesim-probe.", dir=folder)
        try:
            os.write(fd, b"anglesim checks that it can write here\n")
            os.fsync(fd)
        finally:
            os.close(fd)
            os.unlink(probe)
    except OSError as exc:
        raise OutputFolderError(f"{where}: cannot be written ({exc.strerror or exc})") from None
    return folder
