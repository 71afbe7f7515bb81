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
import errno
import os
import stat
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import IO

from slides.errors import InputFileError, OutputFileError, ValidationError

#: Largest text file read whole: a design, study, manifest or README (1 MiB). A YAML
#: file of that size parses in about a second and needs some 50 MB.
MAX_TEXT_BYTES = 1 << 20
#: Largest measurement data file (CSV, UFF, ``.frf``, trace), 64 MiB: its points are
#: read into arrays of about 50 bytes per value (README, "Limits").
MAX_DATA_BYTES = 64 << 20


def _mib(n: int) -> str:
    return f"{n / (1 << 20):.3g} MiB"


def resolved(path: str | Path, *, what: str | None = None) -> Path:
    """``Path(path).resolve()``, with a symlink loop as one InputFileError line.

    >>> resolved("configs/..").name == Path.cwd().name
    True
    """
    try:
        return Path(path).resolve()
    except (RuntimeError, OSError) as exc:  # Python 3.11: RuntimeError("Symlink loop ...")
        raise InputFileError(
            f"is a symlink loop ({exc}); expected a file", source=str(path), field=what
        ) from None


def read_bytes(path: str | Path, *, limit: int = MAX_TEXT_BYTES, what: str = "file") -> bytearray:
    """Read a regular file of at most ``limit`` bytes, checked before reading; the bytes
    are read once into place (a ``bytearray``: the memory of the file, not twice it).

    A missing file, a folder, a device, FIFO or socket (``/dev/zero``, a pipe: they
    would hang or never end), a symlink loop, a file larger than ``limit`` or one that
    cannot be read is one :class:`~slides.errors.InputFileError` line naming the file.
    The size is checked from the file's metadata first, then the read stops at
    ``limit + 1`` bytes, so a file that grows while it is read cannot exceed it (one that
    grew is refused: read it again).
    """
    p = str(path)
    try:
        st = os.stat(p)
    except FileNotFoundError:
        raise InputFileError("file not found", source=p) from None
    except OSError as exc:
        if exc.errno == errno.ELOOP:
            raise InputFileError("is a symlink loop; expected a file", source=p) from None
        raise InputFileError(f"cannot read file ({exc.strerror})", source=p) from None
    if stat.S_ISDIR(st.st_mode):
        raise InputFileError("is a folder, expected a file", source=p)
    if not stat.S_ISREG(st.st_mode):
        raise InputFileError(
            "is not a regular file (a device, pipe or socket); expected a file", source=p
        )
    if st.st_size > limit:
        raise InputFileError(
            f"is {_mib(st.st_size)}, more than the {_mib(limit)} a {what} may have",
            source=p,
        )
    try:
        fd = os.open(p, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except OSError as exc:
        raise InputFileError(f"cannot read file ({exc.strerror})", source=p) from None
    try:
        st = os.fstat(fd)
        if not stat.S_ISREG(st.st_mode):  # replaced since the stat above
            raise InputFileError("is not a regular file; expected a file", source=p)
        buf = bytearray(min(st.st_size, limit) + 1)  # read in place: the bytes once
        with memoryview(buf) as view:
            n = 0
            while n < len(buf):
                got = os.readv(fd, [view[n:]])
                if not got:
                    break
                n += got
    except OSError as exc:
        raise InputFileError(f"cannot read file ({exc.strerror})", source=p) from None
    finally:
        os.close(fd)
    if n > limit:
        raise InputFileError(f"is more than the {_mib(limit)} a {what} may have", source=p)
    if n == len(buf):  # more than its size said: it grew while it was read
        raise InputFileError("changed while it was read; read it again", source=p)
    del buf[n:]
    return buf


def safe_name(name: str, *, what: str, source: str | None = None) -> str:
    """``name`` when it is one plain file name, which cannot leave the folder it is put in.

    Refused with one :class:`~slides.errors.ValidationError` line: empty, ``.``, ``..``,
    anything with a path separator or a NUL, or longer than 120 characters.

    >>> safe_name("study-screw-lead", what="name")
    'study-screw-lead'
    """
    bad = (
        not isinstance(name, str)
        or name.strip(".") == ""
        or len(name) > 120
        or any(c in name for c in ("/", "\\", "\x00"))
        or os.path.isabs(name)
    )
    if bad:
        raise ValidationError(
            f"{name!r} is not a plain name (no '/', '\\', '.' or '..'); a name never names a path",
            source=source,
            field=what,
        )
    return name


def inside(folder: str | Path, name: str, *, what: str, source: str | None = None) -> Path:
    """``folder / name`` for a plain ``name`` (:func:`safe_name`): every path a command
    builds from data (a study name, an FRF id) lies inside the folder the user named."""
    return Path(folder) / safe_name(name, what=what, source=source)


def check_count(value, *, what: str, low: int = 1, high: int) -> int:
    """A size option (``--points``, a grid's points) within ``low..high``, before any work.

    >>> check_count(2000, what="--points", high=100_000)
    2000
    """
    if not (low <= value <= high):
        raise ValidationError(f"{value:,} is outside the bound {low}..{high:,}", field=what)
    return int(value)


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
        try:
            return Path(a).resolve() == Path(b).resolve()
        except (OSError, RuntimeError):  # a symlink loop is no input's path
            return False


def _no_loop(p: Path, what: str) -> None:
    """An output path under a symlink loop is one OutputFileError line, before any work."""
    try:
        p.resolve()
        up = p
        while not up.exists() and up != up.parent:  # a missing part of the path
            up = up.parent
        if up != p and os.path.islink(up) and not up.exists():
            raise OSError(errno.ELOOP, "dangling or looping symlink")
    except (OSError, RuntimeError):  # Python 3.11: RuntimeError("Symlink loop ...")
        raise OutputFileError(
            "lies under a symlink loop or a dangling symlink; expected a path through real folders",
            source=str(p),
            field=what,
        ) from None


def check_output(
    path: str | Path,
    *,
    what: str = "output",
    inputs: Iterable[str | Path] = (),
    suffixes: Iterable[str] | None = None,
    overwrite: bool = False,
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
        When False (the default), an existing file is refused; ``--overwrite`` sets it
        True. Files a command owns (a sweep's ``ranking.md`` and store, ``slides
        table``'s results) pass True.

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
    _no_loop(p, what)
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
        raise OutputFileError("exists (use --overwrite to replace it)", source=str(p), field=what)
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
    overwrite: bool = False,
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
    _no_loop(f, what)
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
            check_output(
                inside(f, n, what=what),
                what=what,
                inputs=inputs,
                suffixes=suffixes,
                overwrite=overwrite,
            )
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


def read_text(path: str | Path, *, limit: int = MAX_TEXT_BYTES, what: str = "text file") -> str:
    """Read a text input as UTF-8 (:func:`read_bytes`: a regular file of at most
    ``limit`` bytes); a missing, unreadable, binary or non-UTF-8 file is one
    :class:`~slides.errors.InputFileError` line (file, what was expected)."""
    raw = read_bytes(path, limit=limit, what=what)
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
