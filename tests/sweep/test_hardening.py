"""Hardening of ``slides sweep`` / ``search`` / ``show``: every file stays inside the
folder the user named, a full disk is one line and resumes, huge studies are refused
without ``--max-cases`` and stream in bounded memory, workers are capped at the CPUs."""

from __future__ import annotations

from pathlib import Path

import pytest
from typer.testing import CliRunner

from slides.cli import app
from slides.errors import SlidesError

ROOT = Path(__file__).resolve().parents[2]
BASE = ROOT / "configs" / "hembrug100.yaml"
runner = CliRunner()


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


def one_error_line(r) -> str:
    assert r.exit_code == 2, r.output
    lines = [ln for ln in r.stderr.splitlines() if ln.strip()]
    assert len(lines) == 1 and lines[0].startswith("error["), r.stderr
    assert "Traceback" not in r.output
    return lines[0]


def snapshot(folder: Path) -> dict:
    return {
        str(p.relative_to(folder)): (p.read_bytes() if p.is_file() else None)
        for p in sorted(folder.rglob("*"))
    }


def study(folder: Path, name: str, body: str, file: str = "s.yaml") -> Path:
    p = folder / file
    p.write_text(f"kind: study\nname: '{name}'\nbase: {BASE}\n" + body)
    return p


ONE_CASE = "variables:\n  - field: axes.x.screw.diameter\n    values: [20 mm]\n"


# --- item 1: a study name is a plain name; every path lies inside --results -------------
@pytest.mark.parametrize("name", ["..", "."])
@pytest.mark.parametrize("command", ["sweep", "search"])
def test_a_dot_name_writes_nothing_beside_results(tmp_path, name, command):
    work = tmp_path / "work"
    (work / "res").mkdir(parents=True)
    (work / "ranking.md").write_text("the user's own notes\n")
    (work / "store.sqlite").write_bytes(b"the user's own file")
    s = study(work, name, ONE_CASE)
    before = snapshot(work)
    r = invoke(command, s, "--results", work / "res", "--no-progress", "-j", 1)
    line = one_error_line(r)
    assert line.startswith("error[E110]") and f"{s}: name: " in line and "plain name" in line
    assert snapshot(work) == before  # nothing beside res/, nothing in it
    assert (work / "ranking.md").read_text() == "the user's own notes\n"


@pytest.mark.parametrize("name", ["..", ".", "a/b", "", "../x"])
def test_no_group_or_folder_is_built_from_a_path_like_name(tmp_path, name):
    from slides.sweep.run import Group, study_folder

    with pytest.raises(SlidesError, match="not a plain name"):
        Group(name, "t")
    with pytest.raises(SlidesError, match="not a plain name"):
        study_folder(tmp_path, name)
    assert study_folder(tmp_path, "designs") == tmp_path / "designs"
