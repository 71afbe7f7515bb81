"""The README stays true: its Table 4.1 block is the committed, regenerated table."""

from pathlib import Path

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
    assert lines == ['pip install -e ".[test]" && slides sweep configs/*.yaml', "pytest"]
