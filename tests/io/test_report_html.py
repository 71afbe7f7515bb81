"""``slides report`` writes one self-contained HTML file; a headless browser
opens it (Chromium from the system packages, skipped with the reason where absent)."""

from __future__ import annotations

import base64
import html as html_text
import json
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest
from typer.testing import CliRunner

from slides.cli import app
from slides.fingerprint import model_fingerprint

runner = CliRunner()
FIELDS = "axes.x.masses.*"  # a short explain summary: the report's wiring, not physics


def invoke(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def study_report(tmp_path_factory, configs):
    """A three-case study swept into ``results/``, its study in ``configs/`` (found by
    name), reported."""
    root = tmp_path_factory.mktemp("report")
    (root / "configs").mkdir()
    (root / "configs" / "tiny.yaml").write_text(
        "kind: study\nname: tiny\ndescription: Tiny lead study\n"
        f"base: {configs / 'hembrug100.yaml'}\n"
        "variables:\n  - name: lead\n    field: [axes.z.screw.lead, axes.x.screw.lead]\n"
        "    values: [5 mm, 6 mm, 8 mm]\n"
    )
    r = invoke(
        "sweep", root / "configs" / "tiny.yaml", "--results", root / "results", "--no-progress"
    )
    assert r.exit_code == 0, r.output
    out = root / "report.html"
    r = invoke("report", root / "results" / "tiny", "--out", out, "--fields", FIELDS)
    assert r.exit_code == 0, r.output
    return out


def _rows(text: str) -> dict:
    """The ranking's rows as the page carries them (JSON, built into the table by its
    script after DOMContentLoaded): ``{"text": [...], "rows": [[class, group, cells]]}``."""
    raw = re.search(r'<script type="application/json" id="ranking-rows">(.*?)</script>', text, re.S)
    return json.loads(raw.group(1))


def _images(text: str) -> list[bytes]:
    return [base64.b64decode(m) for m in re.findall(r'src="data:image/png;base64,([^"]+)"', text)]


def test_study_report_has_the_key_elements(study_report):
    text = study_report.read_text(encoding="utf-8")
    assert text.startswith("<!DOCTYPE html>")
    rows = re.search(r"<table class=\"sortable\" id=\"ranking\">.*?</table>", text, re.S).group(0)
    data = _rows(text)
    assert len(data["rows"]) == 3  # the three cases, built by the page's script
    # feasible rows first, every other row styled as what it is, with its reason
    groups = [g for _, g, _ in data["rows"]]
    assert groups == sorted(groups)
    for cls, _, cells in data["rows"]:
        if cls != "feasible":
            assert cls in ("infeasible", "unstable", "failed") and "violated" in cells[-1]
    # the machine cut-off at 0.1 Hz
    assert all(re.fullmatch(r"\d+\.\d", c[3]) for _, g, c in data["rows"] if c[3])
    # a sticky header, a sort indicator, a filter box, keyboard-usable heads
    assert "position:sticky" in text and 'aria-sort="none"' in rows and 'id="filter"' in text
    assert 'tabindex="0"' in rows and "keydown" in text
    # relative paths only: nothing of the temporary folder's absolute path
    assert str(study_report.parent) not in text
    cells = " ".join(" ".join(c) for _, _, c in data["rows"])
    assert "limited by" in rows and re.search(r"\b[zx]:\w+\b", cells)
    ranking = (study_report.parent / "results" / "tiny" / "ranking.csv").read_text()
    feasible = min(3, ranking.count(",feasible,"))
    assert feasible >= 1
    imgs = _images(text)
    assert len(imgs) == 1 + feasible  # the Pareto front and the best designs' Bode plots
    assert all(i.startswith(b"\x89PNG") for i in imgs)
    assert "id='pareto-h'" in text and text.count("class='utilisation'") == feasible
    assert "id='limited-by'" in text and "machine cut-off" in text
    assert "axes.x.masses.slide" in text  # the explain summary's sensitivities
    assert "kind: study" in text and "name: tiny" in text  # the study definition
    assert model_fingerprint() in text
    assert "http://" not in text and "https://" not in text  # self-contained
    assert "function(" in text and "sortable" in text


def test_design_report(configs, tmp_path):
    out = tmp_path / "design.html"
    r = invoke("report", configs / "hembrug100.yaml", "--out", out, "--fields", FIELDS)
    assert r.exit_code == 0, r.output
    text = out.read_text(encoding="utf-8")
    assert "no Pareto front" in text and len(_images(text)) == 1  # the Bode plot
    assert "Design file" in text and "hembrug100" in text and "id='limited-by'" in text
    assert sorted(p.name for p in tmp_path.iterdir()) == ["design.html"]  # no temp left


def test_report_bad_inputs_exit_2_nothing_written(configs, tmp_path):
    (tmp_path / "empty").mkdir()
    cases = [
        (configs / "hembrug100.yaml", tmp_path / "r.txt"),  # not .html
        (tmp_path / "missing", tmp_path / "r.html"),
        (tmp_path / "empty", tmp_path / "r.html"),  # no ranking.csv
        (configs / "study-screw-lead.yaml", tmp_path / "r.html"),  # a study, not results
    ]
    for target, out in cases:
        r = invoke("report", target, "--out", out)
        assert r.exit_code == 2, (target, r.output)
        assert r.output.startswith("error[") and r.output.count("\n") == 1, r.output
    assert sorted(p.name for p in tmp_path.iterdir()) == ["empty"]


def _chromium() -> str | None:
    """A Chromium that runs (``--version`` answers), or None."""
    for path in (shutil.which("chromium"), shutil.which("chromium-browser"), "/usr/bin/chromium"):
        if path and Path(path).exists():
            try:
                r = subprocess.run([path, "--version"], capture_output=True, text=True, timeout=60)
            except (OSError, subprocess.TimeoutExpired):
                continue
            if r.returncode == 0 and "Chromium" in r.stdout:
                return path
    return None


@pytest.fixture(scope="module")
def chromium():
    """The browser; in CI (``CI`` set, where .ci/run installs it) a missing or broken one
    fails the test instead of skipping it."""
    exe = _chromium()
    if exe is None:
        if os.environ.get("CI"):
            pytest.fail("CI: no working Chromium (.ci/run installs it: apt-get install chromium)")
        pytest.skip("no Chromium (Debian: apt-get install chromium); the browser test needs it")
    return exe


def _say(capsys, text: str) -> None:
    """A figure printed to the terminal even when pytest captures output (CI's log)."""
    with capsys.disabled():
        print(f"\n{text}")


FLAGS = (
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--enable-logging=stderr",
    "--v=0",
)


def _dump(base: list, url: str) -> tuple[str, str]:
    dom = subprocess.run(
        [*base, "--dump-dom", url], capture_output=True, text=True, timeout=120, check=False
    )
    assert dom.returncode == 0, dom.stderr[-2000:]
    return dom.stdout, dom.stderr


def _page_errors(html: str, stderr: str) -> list[str]:
    """Errors of the page: window.onerror's mark on <html>, its text in #js-errors, and
    console errors in Chromium's log."""
    out = []
    if re.search(r"<html[^>]*data-js-error", html):
        out.append("window.onerror")
    shown = re.search(r'<div id="js-errors"[^>]*>(.*?)</div>', html, re.S)
    if shown and shown.group(1).strip():
        out.append(shown.group(1).strip())
    out += [
        ln for ln in stderr.splitlines() if "CONSOLE" in ln and ("Error" in ln or "Uncaught" in ln)
    ]
    return out


@pytest.mark.slow
def test_report_opens_in_headless_chromium(study_report, tmp_path, chromium):
    """Load the file, dump the DOM after the scripts ran, screenshot it: the key
    elements render, the sorting script ran to its end (``data-ready``) and no error
    reached ``window.onerror`` or the console."""
    exe = chromium
    url = study_report.resolve().as_uri()
    base = [exe, *FLAGS, "--virtual-time-budget=10000", f"--user-data-dir={tmp_path / 'profile'}"]
    html, stderr = _dump(base, url)
    assert 'data-ready="1"' in html, html[:500]
    assert not _page_errors(html, stderr), _page_errors(html, stderr)
    assert (
        html.count("<img") == study_report.read_text().count("<img") >= 2
        and 'id="ranking"' in html
        and 'id="limited-by"' in html
    )
    # the check sees an error: the same page with a failing script
    broken = tmp_path / "broken.html"
    broken.write_text(
        study_report.read_text().replace("</body>", "<script>no_such_function()</script></body>")
    )
    html_b, stderr_b = _dump(base, broken.resolve().as_uri())
    assert _page_errors(html_b, stderr_b)
    shot = tmp_path / "shot.png"
    r = subprocess.run(
        [*base, f"--screenshot={shot}", "--window-size=1200,2000", url],
        capture_output=True,
        timeout=120,
        check=False,
    )
    assert r.returncode == 0 and shot.read_bytes().startswith(b"\x89PNG")
    assert shot.stat().st_size > 10_000  # a rendered page, not a blank one


#: what the page does in the browser, run after its own scripts (on load, then a tick):
#: the load time, a sort by cut-off both ways, the filter; the outcome on <body>
PROBE = """window.addEventListener('load',function(){setTimeout(function(){var out={errors:[]};
try{var nav=performance.getEntriesByType('navigation')[0];
out.dcl_ms=nav.domContentLoadedEventEnd-nav.startTime;
var t=document.getElementById('ranking'),heads=t.tHead.rows[0].cells,ci=-1;
for(var i=0;i<heads.length;i++){if(heads[i].textContent.indexOf('cut-off [Hz]')===0)ci=i;}
function state(){var rows=Array.from(t.tBodies[0].rows);return{
groups:rows.map(function(r){return +r.getAttribute('data-group');}),
cut:rows.filter(function(r){return r.getAttribute('data-group')==='0';})
.map(function(r){return parseFloat(r.cells[ci].textContent);})};}
heads[ci].click();out.asc=state();out.asc_sort=heads[ci].getAttribute('aria-sort');
heads[ci].click();out.desc=state();out.desc_sort=heads[ci].getAttribute('aria-sort');
var q=document.getElementById('filter');q.value='infeasible';q.dispatchEvent(new Event('input'));
var rows=Array.from(t.tBodies[0].rows);out.rows=rows.length;
out.shown=rows.filter(function(r){return !r.hidden;}).length;
out.shown_other=rows.filter(function(r){return !r.hidden&&r.className!=='infeasible';}).length;
out.infeasible=rows.filter(function(r){return r.className==='infeasible';}).length;
}catch(e){out.errors.push(String(e));}
document.body.setAttribute('data-probe',JSON.stringify(out));},50);});"""


@pytest.mark.slow
def test_the_shipped_studys_report_in_chromium(tmp_path, chromium, capsys):
    """The report of the shipped study (results/study-screw-lead, 1008 cases) in headless
    Chromium: no console error, sorting by cut-off orders the rows both ways with the
    infeasible ones last, the filter hides rows, and the DOMContentLoaded time is
    printed (goal 0.25 s; measured, not asserted: the machine is shared)."""
    root = Path(__file__).resolve().parents[2]
    out = tmp_path / "study.html"
    r = invoke("report", root / "results" / "study-screw-lead", "--out", out)
    assert r.exit_code == 0, r.output
    page = tmp_path / "probe.html"
    page.write_text(out.read_text().replace("</body>", f"<script>{PROBE}</script></body>"))
    base = [chromium, *FLAGS, "--virtual-time-budget=10000", f"--user-data-dir={tmp_path / 'p'}"]
    dom, stderr = _dump(base, page.resolve().as_uri())
    assert not _page_errors(dom, stderr), _page_errors(dom, stderr)
    d = json.loads(html_text.unescape(re.search(r'data-probe="([^"]*)"', dom).group(1)))
    assert d["errors"] == [], d["errors"]
    n_feasible = d["asc"]["groups"].count(0)
    assert d["rows"] == 1008 and n_feasible > 0
    for way, order in (("asc", 1), ("desc", -1)):
        cut = d[way]["cut"]
        assert len(cut) == n_feasible and all(
            order * (b - a) >= 0 for a, b in zip(cut[:-1], cut[1:], strict=True)
        )
        assert d[way]["groups"] == sorted(d[way]["groups"])  # infeasible rows last
    assert (d["asc_sort"], d["desc_sort"]) == ("ascending", "descending")
    assert d["shown"] == d["infeasible"] > 0 and d["shown_other"] == 0 and d["shown"] < d["rows"]
    version = subprocess.run([chromium, "--version"], capture_output=True, text=True).stdout.strip()
    _say(
        capsys,
        f"{version}: DOMContentLoaded {d['dcl_ms']:.0f} ms for {d['rows']} designs (goal 250 ms)",
    )
