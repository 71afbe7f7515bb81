"""The README stays true: its Table 4.1 block is the committed, regenerated table, and
its example outputs are what the commands print (issue 10 item 14)."""

from pathlib import Path

import pytest

from slides import readme as rd
from slides import table41

ROOT = Path(__file__).resolve().parents[1]


def test_readme_table_is_current():
    readme = (ROOT / "README.md").read_text()
    md = (ROOT / "results" / "table_4_1.md").read_text()
    assert table41.readme_block(md) in readme, "run: slides table --readme README.md"


def test_readme_two_setup_commands():
    readme = (ROOT / "README.md").read_text()
    block = readme.split("## Set-up: two commands", 1)[1].split("```bash", 1)[1].split("```", 1)[0]
    lines = [ln for ln in block.strip().splitlines() if ln.strip()]
    assert lines == [
        'pip install -c .ci/constraints.txt -e ".[test]" && slides sweep configs/*.yaml',
        "pytest",
    ]
    assert (ROOT / ".ci" / "constraints.txt").is_file()


def test_locked_versions_cover_the_dependencies():
    """Every package pyproject.toml asks for (and the test extra) is pinned in the lock."""
    import re

    import tomllib

    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    wanted = [*project["dependencies"], *project["optional-dependencies"]["test"]]
    names = {re.split(r"[\[<>=! ]", w, maxsplit=1)[0].lower().replace("_", "-") for w in wanted}
    pins = {}
    for line in (ROOT / ".ci" / "constraints.txt").read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, version = line.partition("==")
            pins[name.lower().replace("_", "-")] = version
    missing = sorted(n for n in names if n not in pins)
    assert not missing, f"not in the lock (run .ci/drift --lock): {missing}"


@pytest.mark.slow  # every example re-run (about 30 s); CI also runs `python -m slides.readme --check`
def test_readme_examples_are_current():
    found = rd.names_in((ROOT / "README.md").read_text())
    assert {"run", "sweep", "show", "search"} <= set(found)
    assert rd.stale(ROOT / "README.md") == [], "run: python -m slides.readme --write"


def test_a_stale_example_is_caught(tmp_path, capsys):
    # the README's run block with one number changed, as after a model change
    text = (ROOT / "README.md").read_text()
    block = next(b for b in rd._BLOCK.finditer(text) if b.group("name") == "run").group(0)
    assert "machine cut-off: " in block
    old = tmp_path / "README.md"
    old.write_text("# x\n\n" + block.replace("machine cut-off: ", "machine cut-off: 1") + "\n")
    assert rd.stale(old, root=ROOT) == ["run"]
    fresh = rd.refresh(old.read_text(), rd.examples(ROOT, names=["run"]))
    assert fresh == "# x\n\n" + block + "\n"
    bad = tmp_path / "bad.md"
    bad.write_text("<!-- example:nope begin -->\n<!-- example:nope end -->\n")
    assert rd.main(["--check", str(bad)]) == 2
    assert "unknown example 'nope'" in capsys.readouterr().err


def test_policy_written_once():
    readme = (ROOT / "README.md").read_text()
    assert readme.count("## Errors, exit codes and output files") == 1
    section = readme.split("## Errors, exit codes and output files", 1)[1].split("\n## ", 1)[0]
    for words in (
        "exit code **2**",
        "exit code **3**",
        "130",
        "before any work",
        "atomic",
        "inode",
        "ever unlinked",
    ):
        assert words in section, words


@pytest.mark.parametrize("script", [".ci/run", ".ci/drift"])
def test_ci_scripts_use_the_lock(script):
    text = (ROOT / script).read_text()
    if script == ".ci/run":
        assert "readme_command 1" in text and "slides.readme --check" in text
    else:
        assert "--upgrade -e" in text and ".ci/constraints.txt" in text
