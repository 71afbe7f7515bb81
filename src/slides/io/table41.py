"""File-level twin of ``slides table``: the Table 4.1 machines read from a configs
folder, the table written as ``table_4_1.csv`` and ``.md`` (and into a README block).

The table itself is :mod:`slides.table41` (machines in, rows out).
"""

from __future__ import annotations

from pathlib import Path

from slides.errors import InputFileError
from slides.files import atomic_write, check_folder, check_output, make_folder, read_text
from slides.io.readers.designs import load_machine
from slides.model.design import Machine
from slides.table41 import MACHINES, Row, compute, to_csv, to_markdown, with_readme_block

OUTPUTS = ("table_4_1.csv", "table_4_1.md")


def load_machines(configs_dir: str | Path = "configs") -> dict[str, Machine]:
    """Every machine of :data:`slides.table41.MACHINES`, read from ``configs_dir``."""
    cdir = Path(configs_dir)
    return {name: load_machine(cdir / name) for name in dict.fromkeys(MACHINES.values())}


def compute_files(configs_dir: str | Path = "configs", *, transform=None) -> list[Row]:
    """:func:`slides.table41.compute` on the machines in ``configs_dir``."""
    return compute(load_machines(configs_dir), transform=transform)


def table_files(rows: list[Row]) -> dict[str, str]:
    """``{file name: text}`` of the table's outputs (:data:`OUTPUTS`)."""
    return {"table_4_1.csv": to_csv(rows), "table_4_1.md": to_markdown(rows)}


def check_outputs(out: str | Path, *, readme: str | Path | None = None) -> str | None:
    """Check, before any work, that ``out/table_4_1.{csv,md}`` and ``readme`` can be
    written: one :class:`~slides.errors.OutputFileError` line otherwise (a read-only
    folder included), nothing written. A ``readme`` must hold the block's markers.

    Returns
    -------
    str or None
        The README's text (to refresh its block once the table is computed).
    """
    check_folder(out, what="--out", names=OUTPUTS, overwrite=True)  # files it owns
    if readme is None:
        return None
    text = read_text(readme)
    try:
        with_readme_block(text, "title\n\n")  # are the markers there?
    except ValueError as exc:
        raise InputFileError(str(exc).splitlines()[0], source=str(readme)) from None
    check_output(readme, what="--readme", overwrite=True)  # only its own block changes
    return text


def stale_outputs(
    out: str | Path, files: dict[str, str], *, readme: str | Path | None = None
) -> list[str]:
    """The names of ``files`` whose copy in ``out`` is missing, unreadable or differs,
    and ``readme`` when its table block differs from the table (``--check --readme``)."""
    stale = []
    if readme is not None:
        text = read_text(readme)
        try:
            if with_readme_block(text, files["table_4_1.md"]) != text:
                stale.append(str(readme))
        except ValueError as exc:
            raise InputFileError(str(exc).splitlines()[0], source=str(readme)) from None
    for name, text in files.items():
        try:
            same = read_text(Path(out) / name) == text
        except InputFileError:
            same = False  # missing or unreadable counts as differing
        if not same:
            stale.append(name)
    return stale


def write_outputs(
    out: str | Path,
    files: dict[str, str],
    *,
    readme: str | Path | None = None,
    readme_text: str | None = None,
) -> None:
    """Write ``files`` into ``out`` and, with ``readme``, its refreshed table block
    (``readme_text``: the README as read by :func:`check_outputs`), each atomically."""
    folder = make_folder(out, what="--out")
    for name, text in files.items():
        atomic_write(folder / name, text)
    if readme is not None and readme_text is not None:
        atomic_write(readme, with_readme_block(readme_text, files["table_4_1.md"]))
