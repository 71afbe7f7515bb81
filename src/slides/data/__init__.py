"""Reference data shipped with the package (see README.md here)."""

from __future__ import annotations

import csv
from importlib.resources import files


def thesis_table(name: str) -> list[dict[str, str]]:
    """Rows of ``src/slides/data/thesis/<name>.csv`` as dicts of strings."""
    text = files("slides.data").joinpath("thesis", f"{name}.csv").read_text()
    return list(csv.DictReader(text.splitlines()))
