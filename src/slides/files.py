"""Safe output files: checked before the work starts, written atomically, never lost.

The policy every command follows (README, "Errors and exit codes"):

* an output path is checked **before** any work (:func:`check_output`): its folder
  exists and is writable, it is not a folder, it is not one of the command's inputs
  (compared by inode, so a hard link or a symlink to an input is caught), its
  extension names a format the command can write, and an existing file is only
  replaced when the user said so;
* the file is written to a temporary file in the same folder and renamed into place
  (:func:`atomic_write`), so a failed or interrupted run leaves the old file intact;
* nothing the command did not create is ever unlinked: on failure only the temporary
  file is removed.

This module sits beside :mod:`slides.errors` at the bottom of the package: any layer
that writes a file may use it.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO

from slides.errors import InputFileError, OutputFileError


def same_file(a: str | Path, b: str | Path) -> bool:
    """True when ``a`` and ``b`` are the same file on disk (same device and inode).

    Catches hard links and symlinks that a comparison of resolved paths misses; a path
    that does not exist is the same as another only if both resolve to one path.

    >>> same_file(__file__, __file__)
    True
    """
    try:
        return os.path.samefile(a, b)
    except OSError:
        return Path(a).resolve() == Path(b).resolve()


def check_output(
    path: str | Path,
    *,
    what: str = "output",
    inputs: Iterable[str | Path] = (),
    suffixes: Iterable[str] | None = None,
    overwrite: bool = True,
) -> Path:
    """Check that ``path`` can be written, before any work is done.

    Parameters
    ----------
    path : path-like
        The file the command will write.
    what : str
        What the file is, for the message (``"--plot"``, ``"--out"``).
    inputs : iterable of path-like
        Files the command reads (a design and every file it ``extends``); writing onto
        any of them is refused.
    suffixes : iterable of str, optional
        Extensions the writer supports (lower case, with the dot, e.g. ``(".png",)``);
        ``None`` accepts any.
    overwrite : bool
        When False, an existing file is refused (``--force`` sets it True).

    Returns
    -------
    Path
        ``path`` as a :class:`~pathlib.Path`.

    Raises
    ------
    OutputFileError
        One line naming the option, the path and what was expected.
    """
    p = Path(path)
    if suffixes is not None:
        allowed = tuple(s.lower() for s in suffixes)
        if p.suffix.lower() not in allowed:
            got = f"{p.suffix!r}" if p.suffix else "no extension"
            raise OutputFileError(
                f"expected a file name ending in {' or '.join(allowed)}, got {got}",
                source=str(p),
                field=what,
            )
    if p.is_dir():
        raise OutputFileError("is a folder, expected a file name", source=str(p), field=what)
    for q in inputs:
        if Path(q).exists() and same_file(p, q):
            raise OutputFileError(
                f"is an input of this command ({q}); choose another file",
                source=str(p),
                field=what,
            )
    if p.exists() and not overwrite:
        raise OutputFileError("exists (use --force to replace it)", source=str(p), field=what)
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.is_dir():
        raise OutputFileError(f"folder {parent} does not exist", source=str(p), field=what)
    if not os.access(parent, os.W_OK | os.X_OK):
        raise OutputFileError(f"folder {parent} is not writable", source=str(p), field=what)
    if p.exists() and not os.access(p, os.W_OK):
        raise OutputFileError("is not writable", source=str(p), field=what)
    return p


def check_folder(
    folder: str | Path,
    *,
    what: str,
    names: Iterable[str] = (),
    inputs: Iterable = (),
    suffixes: Iterable[str] | None = None,
) -> Path:
    """Check a folder the command writes files ``names`` into, before any work.

    The folder either exists (a folder, writable) or will be created: then the nearest
    existing folder above it must be writable and nothing on the way may be a file. Each
    file that already exists in it is checked with :func:`~slides.files.check_output`
    (not an input, not a folder, writable).

    Raises
    ------
    OutputFileError
        One line naming the option, the path and what was expected.
    """
    f = Path(folder)
    inputs = list(inputs)
    for q in inputs:
        if Path(q).exists() and same_file(f, q):
            raise OutputFileError("is an input of this command", source=str(f), field=what)
    if f.exists():
        if not f.is_dir():
            raise OutputFileError("is a file, expected a folder", source=str(f), field=what)
        if not os.access(f, os.W_OK | os.X_OK):
            raise OutputFileError(
                "folder is read-only; nothing was changed", source=str(f), field=what
            )
        for n in names:
            check_output(f / n, what=what, inputs=inputs, suffixes=suffixes)
        return f
    up = f.parent if str(f.parent) else Path(".")
    while not up.exists():
        up = up.parent
    if not up.is_dir():
        raise OutputFileError(f"{up} is a file, expected a folder", source=str(f), field=what)
    if not os.access(up, os.W_OK | os.X_OK):
        raise OutputFileError(
            f"folder {up} is read-only; nothing was changed", source=str(f), field=what
        )
    return f


def make_folder(folder: str | Path, *, what: str) -> Path:
    """Make ``folder`` (and its parents) if missing; a failure is one OutputFileError line."""
    f = Path(folder)
    try:
        f.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise OutputFileError(
            f"cannot make the folder ({exc.strerror})", source=str(f), field=what
        ) from None
    return f


@contextlib.contextmanager
def atomic_open(path: str | Path, mode: str = "w", **kwargs) -> Iterator[IO]:
    """Open a temporary file beside ``path``; on success rename it onto ``path``.

    On any exception the temporary file is removed and ``path`` is untouched. The new
    file gets the permissions of the file it replaces (or the umask's default).

    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> with atomic_open(d / "a.txt") as f:
    ...     _ = f.write("hello")
    >>> (d / "a.txt").read_text()
    'hello'
    """
    p = Path(path)
    parent = p.parent if str(p.parent) else Path(".")
    if "b" not in mode:
        kwargs.setdefault("encoding", "utf-8")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{p.name}.", suffix=".tmp", dir=parent)
    except OSError as exc:
        raise OutputFileError(f"cannot write in {parent} ({exc.strerror})", source=str(p)) from None
    try:
        with os.fdopen(fd, mode, **kwargs) as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        try:
            mode_bits = os.stat(p).st_mode & 0o7777
        except OSError:
            umask = os.umask(0)
            os.umask(umask)
            mode_bits = 0o666 & ~umask
        os.chmod(tmp, mode_bits)
        os.replace(tmp, p)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)  # only the temporary file this function created
        raise


def atomic_write(path: str | Path, data: str | bytes) -> Path:
    """Write ``data`` (text as UTF-8, or bytes) to ``path`` atomically (:func:`atomic_open`)."""
    mode = "wb" if isinstance(data, bytes) else "w"
    try:
        with atomic_open(path, mode) as f:
            f.write(data)
    except OSError as exc:
        raise OutputFileError(f"cannot write ({exc.strerror})", source=str(path)) from None
    return Path(path)


def read_text(path: str | Path) -> str:
    """Read a text input as UTF-8; a missing, unreadable, binary or non-UTF-8 file is
    one :class:`~slides.errors.InputFileError` line (file, what was expected)."""
    p = Path(path)
    try:
        raw = p.read_bytes()
    except FileNotFoundError:
        raise InputFileError("file not found", source=str(path)) from None
    except IsADirectoryError:
        raise InputFileError("is a folder, expected a file", source=str(path)) from None
    except OSError as exc:
        raise InputFileError(f"cannot read file ({exc.strerror})", source=str(path)) from None
    if b"\x00" in raw:
        raise InputFileError("is a binary file, expected UTF-8 text", source=str(path))
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line = raw[: exc.start].count(b"\n") + 1
        raise InputFileError(
            f"is not UTF-8 text (byte 0x{raw[exc.start]:02x} at line {line}); save it as UTF-8",
            source=str(path),
        ) from None
