"""A small study over the baseline for driver, store and CLI tests."""

from __future__ import annotations

import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def write_study(
    folder: Path, name: str = "mini", extra: str = "", n_dia: int = 2, n_lead: int = 2
) -> Path:
    """2 x ``n_dia`` x ``n_lead`` cases (at most 4 x 4 x 2 = 32) over the baseline."""
    dias = ", ".join(["20 mm", "32 mm", "25 mm", "40 mm"][:n_dia])
    leads = ", ".join(["6 mm", "8 mm", "5 mm", "10 mm"][:n_lead])
    text = (
        textwrap.dedent(
            f"""\
        kind: study
        name: {name}
        base: {ROOT / "configs" / "hembrug100.yaml"}
        variables:
          - name: x_diameter
            field: axes.x.screw.diameter
            values: [{dias}]
          - name: lead
            field: axes.z.screw.lead
            values: [{leads}]
          - name: dsc
            field: [axes.z.drive.dsc, axes.x.drive.dsc]
            values: [false, true]
        couplings:
          - equal: [axes.z.screw.lead, axes.x.screw.lead]
        """
        )
        + extra
    )
    p = folder / f"{name}.yaml"
    p.write_text(text)
    return p


@pytest.fixture
def mini_study(tmp_path):
    return write_study(tmp_path)


@pytest.fixture
def study_text(tmp_path):
    """Write a study with ``body`` (variables etc.) over the baseline; returns its path."""

    def write(body: str, name: str = "s") -> Path:
        p = tmp_path / f"{name}.yaml"
        p.write_text(
            f"kind: study\nname: {name}\nbase: {ROOT / 'configs' / 'hembrug100.yaml'}\n" + body
        )
        return p

    return write


@pytest.fixture
def make_study(tmp_path):
    """``make_study(name, n_dia, n_lead)``: the mini study with 2 x n_dia x n_lead cases."""

    def make(name: str = "mini", n_dia: int = 2, n_lead: int = 2) -> Path:
        return write_study(tmp_path, name=name, n_dia=n_dia, n_lead=n_lead)

    return make
