"""What a command reads and may write, for :func:`slides.files.check_output`.

Every command checks its output paths **before** it starts work (README, "Errors, exit
codes and output files"). To refuse an output that is one of its inputs -- compared by
inode, so a hard link or a symlink is caught -- it needs the list of files it reads:

* :func:`design_inputs`: a design file and every file of its ``extends`` chain;
* :func:`manifest_inputs`: a measurement manifest, every data file it lists and the
  design (with its chain) of its ``machine`` field;
* :func:`check_plot`, :func:`check_report`: the checks of the common output kinds,
  with the formats their writers support (folders: :func:`slides.files.check_folder`).

Reading here is best effort: a file that cannot be read or parsed ends its chain (the
command's own loader reports it properly, as one line).
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from slides.errors import OutputFileError, SlidesError
from slides.files import check_output, resolved

#: Formats matplotlib writes for every plot (chosen by the extension).
PLOT_SUFFIXES = (".png", ".pdf", ".svg")
#: Markdown reports.
REPORT_SUFFIXES = (".md",)
#: Design files.
DESIGN_SUFFIXES = (".yaml", ".yml")


def _yaml_mapping(path: Path) -> dict | None:
    from slides.io.readers.yaml_files import read_yaml

    try:
        data = read_yaml(path)
    except SlidesError:
        return None
    return data if isinstance(data, dict) else None


def design_inputs(path: str | Path) -> list[Path]:
    """``path`` and every file it ``extends`` (relative to the extending file), in order.

    Examples
    --------
    >>> [p.name for p in design_inputs("configs/hembrug100-z40-8-x32-8.yaml")]
    ['hembrug100-z40-8-x32-8.yaml', 'hembrug100.yaml']
    """
    out = [Path(path)]
    try:
        seen = {resolved(path)}
    except SlidesError:
        return out
    p = Path(path)
    while True:
        data = _yaml_mapping(p)
        parent = None if data is None else data.get("extends")
        if not isinstance(parent, str):
            return out
        try:
            p = resolved(p.parent / parent)
        except SlidesError:
            return out
        if p in seen:
            return out
        seen.add(p)
        out.append(p)


def manifest_inputs(path: str | Path) -> list[Path]:
    """A manifest, the data files it lists and its ``machine`` design (with its chain)."""
    out = [Path(path)]
    data = _yaml_mapping(Path(path))
    if data is None:
        return out
    base = Path(path).parent
    for group in ("frfs", "peak_tables", "mode_tables"):
        entries = data.get(group)
        for entry in entries if isinstance(entries, list) else ():
            if isinstance(entry, dict) and isinstance(entry.get("file"), str):
                out.append(Path(os.path.normpath(base / entry["file"])))
    if isinstance(data.get("machine"), str):
        out += design_inputs(Path(os.path.normpath(base / data["machine"])))
    return out


def check_plot(
    path: str | Path, *, what: str = "--plot", inputs: Iterable = (), overwrite: bool = False
) -> Path:
    """:func:`~slides.files.check_output` for a plot (``.png``, ``.pdf`` or ``.svg``),
    and that matplotlib can plot (:func:`slides.io.plots.figures.check_plotting`)."""
    out = check_output(path, what=what, inputs=inputs, suffixes=PLOT_SUFFIXES, overwrite=overwrite)
    check_plotting()
    return out


def check_plotting():
    """Check, before any work, that matplotlib can be imported to write plots; returns
    ``matplotlib.pyplot`` on the non-interactive Agg backend.

    matplotlib validates ``MPLBACKEND`` when it is imported: a value that names no
    backend (``MPLBACKEND=bogus``) makes every plot fail. Commands that write a plot call
    this first (through :func:`check_plot`), so the problem is one line and exit 2 before
    the work; commands without plots never import matplotlib.

    Raises
    ------
    OutputFileError
        One line naming the variable, its value and what to do.
    """
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except (ValueError, ImportError) as exc:
        backend = os.environ.get("MPLBACKEND")
        why = (
            f"MPLBACKEND={backend!r} names no matplotlib backend; unset it or set it to agg "
            "(slides writes plot files with Agg)"
            if backend is not None
            else f"matplotlib cannot be imported ({exc})"
        )
        raise OutputFileError(f"cannot plot: {why}", field="--plot") from None
    return plt


def check_report(
    path: str | Path, *, what: str = "--report", inputs: Iterable = (), overwrite: bool = False
) -> Path:
    """:func:`~slides.files.check_output` for a Markdown report (``.md``)."""
    return check_output(
        path, what=what, inputs=inputs, suffixes=REPORT_SUFFIXES, overwrite=overwrite
    )
