"""Reference data shipped with the package (see README.md here)."""

from __future__ import annotations

import csv
from importlib.resources import files


def thesis_table(name: str) -> list[dict[str, str]]:
    """Rows of ``src/slides/data/thesis/<name>.csv`` as dicts of strings."""
    text = files("slides.data").joinpath("thesis", f"{name}.csv").read_text()
    return list(csv.DictReader(text.splitlines()))


def halton_table() -> dict[int, list[list[float]]]:
    """The stored scrambled Halton points (``qmc/halton_seed0.csv``): per dimension ``d``
    its points in order, each a list of ``d`` coordinates in [0, 1)."""
    text = files("slides.data").joinpath("qmc", "halton_seed0.csv").read_text()
    out: dict[int, list[list[float]]] = {}
    rows = [ln for ln in text.splitlines() if ln and not ln.startswith("#")]
    for line in rows[1:]:
        d, _, *coords = line.split(",")
        out.setdefault(int(d), []).append([float(c) for c in coords])
    return out
