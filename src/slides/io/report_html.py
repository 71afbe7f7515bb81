"""``slides report``: one self-contained HTML file a colleague can open.

For a study folder (``results/<study>``, its ``ranking.csv``) or one design file: the
ranking (sortable, a few lines of inline JavaScript), the Pareto front, the best
designs' Bode plots and constraint utilisations, the explain summary of the best
design (:func:`slides.analyses.explain.explain`), the study definition (or the design
file) and the model version. Images are PNG (matplotlib) embedded as base64; no server,
no file beside it.

The best designs of a study are re-evaluated: their designs are found by the case key
of ``ranking.csv`` among the cases of the study file (``--study``, else the study of
that name in ``configs/``) or, for the ``designs`` group, among the design files there.
"""

from __future__ import annotations

import base64
import csv
import html
import json
import tempfile
from dataclasses import dataclass
from pathlib import Path

from slides.errors import InputFileError, SlidesError
from slides.files import read_text
from slides.io.writers.results import cell

#: ranking columns the HTML table shows (all rows of ranking.csv)
COLUMNS = (
    ("rank", "#"),
    ("name", "name"),
    ("status", "status"),
    ("cutoff_hz", "cut-off [Hz]"),
    ("cutoff_axis", "cut-off axis"),
    ("z_cutoff_hz", "z [Hz]"),
    ("x_cutoff_hz", "x [Hz]"),
    ("kxp_per_s", "kxp [1/s]"),
    ("kxp_limiting_axis", "kxp set by"),
    ("limited_by", "limited by"),
    ("z_diameter_mm", "z d0 [mm]"),
    ("z_lead_mm", "z lead [mm]"),
    ("x_diameter_mm", "x d0 [mm]"),
    ("x_lead_mm", "x lead [mm]"),
    ("position_clock_hz", "Tp clock [Hz]"),
    ("speed_clock_hz", "Tv clock [Hz]"),
    ("dsc", "DSC"),
    ("max_utilisation", "max utilisation"),
)
#: best designs shown with Bode plots and utilisations
TOP = 3
#: rows of each status group the ranking table shows (the first in ``ranking.csv``, which
#: holds them all); a study's ranking is read one row at a time, never whole
REPORT_ROWS = 1000
#: sensitivities listed in the explain summary
SENSITIVITIES = 10

STYLE = """
body{font-family:system-ui,sans-serif;margin:2em;max-width:1300px;color:#222}
table{border-collapse:collapse;font-size:13px;margin:.5em 0 1.5em}
th,td{border:1px solid #ccc;padding:2px 6px;text-align:right}
td.t,th.t{text-align:left;white-space:nowrap}
.scroll{max-height:480px;overflow:auto;display:inline-block;border:1px solid #ccc}
table.sortable th{cursor:pointer;background:#e8ecf8}
table.sortable thead th{position:sticky;top:0;z-index:1}
table.sortable th:focus{outline:2px solid #0072B2;outline-offset:-2px}
th[aria-sort=ascending]::after{content:" \\25B2"}
th[aria-sort=descending]::after{content:" \\25BC"}
tr.infeasible td,tr.unstable td,tr.failed td{background:#fbeaea;color:#6b1a1a}
.bar{display:inline-block;height:9px;background:#4a8;margin-right:4px;vertical-align:middle}
.bad{background:#d44}
pre{background:#f6f6f6;padding:1em;overflow:auto;font-size:12px}
#js-errors{color:#b00;white-space:pre}
img{max-width:100%}
"""

ERROR_HOOK = """window.onerror=function(msg,src,line){var e=document.getElementById('js-errors');
if(e){e.hidden=false;e.textContent+=msg+' (line '+line+')\\n';}
document.documentElement.setAttribute('data-js-error','1');};"""

ROWS_JS = """function slidesRows(){var d=document.getElementById('ranking-rows'),
t=document.getElementById('ranking');if(!d||!t)return;var data=JSON.parse(d.textContent),
b=t.tBodies[0],f=document.createDocumentFragment();data.rows.forEach(function(r){
var tr=document.createElement('tr');tr.className=r[0];tr.setAttribute('data-group',r[1]);
r[2].forEach(function(v,i){var td=document.createElement('td');if(data.text[i])td.className='t';
td.textContent=v;tr.appendChild(td);});f.appendChild(tr);});b.appendChild(f);}
"""

SORT_JS = """slidesRows();document.querySelectorAll('table.sortable').forEach(function(t){
var heads=t.querySelectorAll('th');
heads.forEach(function(th,i){function sort(){
var b=t.tBodies[0],rows=Array.from(b.rows),asc=th.getAttribute('aria-sort')!=='ascending';
heads.forEach(function(h){h.setAttribute('aria-sort','none');});
th.setAttribute('aria-sort',asc?'ascending':'descending');
rows.sort(function(a,c){var ga=+(a.getAttribute('data-group')||0),gc=+(c.getAttribute('data-group')||0);
if(ga!==gc)return ga-gc;var x=a.cells[i].textContent,y=c.cells[i].textContent,
nx=parseFloat(x),ny=parseFloat(y),r=(isNaN(nx)||isNaN(ny))?x.localeCompare(y):nx-ny;
return asc?r:-r;});var f=document.createDocumentFragment();
rows.forEach(function(r){f.appendChild(r);});b.appendChild(f);}
th.addEventListener('click',sort);
th.addEventListener('keydown',function(e){if(e.key==='Enter'||e.key===' '){e.preventDefault();sort();}});});});
var q=document.getElementById('filter'),t=document.getElementById('ranking');
if(q&&t){var n=document.getElementById('shown-rows');q.addEventListener('input',function(){
var v=q.value.toLowerCase(),k=0;Array.from(t.tBodies[0].rows).forEach(function(r){
var on=!v||r.textContent.toLowerCase().indexOf(v)>=0;r.hidden=!on;if(on)k++;});
n.textContent=v?k+' of '+t.tBodies[0].rows.length+' rows':'';});}
document.body.setAttribute('data-ready','1');"""


@dataclass(frozen=True)
class Source:
    """What a report is made from."""

    title: str
    kind: str  # "study" or "design"
    records: list
    definition_name: str
    definition_text: str
    machines: dict  # case key -> Machine (the designs the report can re-evaluate)
    objective: str
    sense: str
    inputs: tuple
    #: the ranking of a study's ``ranking.csv`` (its first rows per status group)
    ranking: object = None
    #: how many cases the ranking has (``records`` may hold fewer)
    total: int | None = None

    @property
    def count(self) -> int:
        return len(self.records) if self.total is None else self.total


def _esc(x) -> str:
    return html.escape("" if x is None else str(x))


def _png(data: bytes, alt: str) -> str:
    """An embedded PNG, decoded off the page's critical path (async, lazy)."""
    return (
        f'<img alt="{_esc(alt)}" decoding="async" loading="lazy" '
        f'src="data:image/png;base64,{base64.b64encode(data).decode()}">'
    )


def _value(text: str):
    if text == "":
        return None
    if text in ("yes", "no"):
        return text == "yes"
    try:
        return float(text)
    except ValueError:
        return text


def _ranking_file(folder: Path) -> Path:
    path = Path(folder) / "ranking.csv"
    if not path.is_file():
        raise InputFileError(
            "no ranking.csv here; expected a study folder written by slides sweep "
            "(results/<study>) or a design file",
            source=str(folder),
        )
    return path


def ranking_rows(path: Path):
    """The records of a ``ranking.csv`` one at a time (numbers as floats, yes/no as
    booleans): a study's ranking may be larger than memory should hold."""
    try:
        with open(path, encoding="utf-8-sig", newline="") as f:
            rows = csv.DictReader(f)
            if not rows.fieldnames or "cutoff_hz" not in rows.fieldnames:
                raise InputFileError("not a slides ranking (no cutoff_hz column)", source=str(path))
            for r in rows:
                yield {k: _value(v) for k, v in r.items()}
    except UnicodeDecodeError:
        raise InputFileError(
            "is not UTF-8 text; expected a ranking.csv", source=str(path)
        ) from None
    except (OSError, csv.Error) as exc:
        raise InputFileError(f"cannot read the ranking ({exc})", source=str(path)) from None


def read_ranking(folder: Path) -> list[dict]:
    """The records of ``folder/ranking.csv``, in memory (a small ranking)."""
    path = _ranking_file(folder)
    rows = list(ranking_rows(path))
    if not rows:
        raise InputFileError("not a slides ranking (no cutoff_hz column)", source=str(path))
    return rows


def _study_machines(st, base, recs, want: int, *, source: str) -> dict:
    """Case key -> Machine of the first ``want`` of ``recs`` (in their order) that are
    cases of the study ``st``. Each is built alone from its position (its name is
    ``<study>-<position>``), so a large study is never generated whole; only a record
    whose position does not give its key (the study changed since the sweep) is looked
    for among all the study's cases, one case at a time."""
    from slides.sweep.study import cases_at, generate

    prefix = f"{st.name}-"
    found: dict = {}  # key -> Machine, or None when its position holds another design
    done = 0
    while done < len(recs) and sum(found.get(r.get("key")) is not None for r in recs[:done]) < want:
        chunk, done = recs[done : done + 16], done + 16  # a few at a time: the first suffice
        at = {}
        for r in chunk:
            name = str(r.get("name") or "")
            if name.startswith(prefix) and name[len(prefix) :].isdigit():
                at[int(name[len(prefix) :])] = r.get("key")
        for c in cases_at(st, base, at, source=source):
            if c.machine is not None and at[int(c.label[len(prefix) :])] == c.key:
                found[c.key] = c.machine
        for r in chunk:
            found.setdefault(r.get("key"), None)
    # an invalid design has no machine (its key says so): never looked for
    missing = {
        k
        for r in recs[:done]
        if found.get(k := r.get("key")) is None and not str(k).startswith("invalid-")
    }
    if missing:  # not where their names say: look for them among all the cases
        for c in generate(st, base, source=source):
            if c.key in missing and c.machine is not None:
                found[c.key] = c.machine
                missing.discard(c.key)
                if not missing:
                    break
    chosen = [r.get("key") for r in recs[:done] if found.get(r.get("key")) is not None]
    return {k: found[k] for k in chosen[:want]}


def _find_study(folder: Path, study: Path | None) -> Path | None:
    from slides.io.readers.yaml_files import read_yaml

    if study is not None:
        return study
    for d in (folder.resolve().parent.parent / "configs", Path("configs")):
        for p in sorted(d.glob("*.yaml")) if d.is_dir() else []:
            try:
                data = read_yaml(p)
            except SlidesError:
                continue
            if data.get("kind") == "study" and data.get("name") == folder.name:
                return p
    return None


def _design_files(folder: Path) -> dict:
    from slides.io.readers.designs import load_machine
    from slides.io.readers.yaml_files import read_yaml
    from slides.sweep.cases import design_key

    out = {}
    for d in (folder.resolve().parent.parent / "configs", Path("configs")):
        for p in sorted(d.glob("*.yaml")) if d.is_dir() else []:
            try:
                if read_yaml(p).get("kind") == "study":
                    continue
                m = load_machine(p)
            except SlidesError:
                continue
            out.setdefault(design_key(m), m)
    return out


def study_source(folder: Path, *, study: Path | None = None) -> Source:
    """A results folder, its study file (found or given) and the designs of its cases."""
    from slides.io.readers.study import load_study
    from slides.sweep.ranking import DEFAULT_OBJECTIVE, rank_sorted

    folder = Path(folder)
    csv_path = _ranking_file(folder)
    path = _find_study(folder, study)
    objective, sense = DEFAULT_OBJECTIVE, "min"
    inputs = [csv_path]
    st = base = None
    if path is not None:
        st, base = load_study(path)
        objective, sense = st.pareto.objective, st.pareto.sense
    # ranking.csv is in ranking order: streamed, its first rows of each status kept
    ranking = rank_sorted(
        lambda: ranking_rows(csv_path), objective=objective, sense=sense, top=REPORT_ROWS
    )
    if not ranking.total:
        raise InputFileError("not a slides ranking (no cutoff_hz column)", source=str(csv_path))
    records = [*ranking.feasible, *ranking.infeasible, *ranking.unstable, *ranking.failed]
    if st is not None:
        src = str(path)
        machines = _study_machines(st, base, ranking.feasible, TOP, source=src)
        if not machines:  # no feasible case to show: the first case that is one
            machines = _study_machines(st, base, records, 1, source=src)
        title = st.description or f"Study {st.name}"
        text = read_text(path)
        name = shown_path(path)
        inputs.append(path)
    else:
        machines = _design_files(folder) if folder.name == "designs" else {}
        title = "Design files ranked by machine cut-off" if machines else f"Study {folder.name}"
        name = "design files" if machines else "(study file not found; give --study)"
        text = "\n".join(f"{m.name}" for m in machines.values())
    return Source(
        title,
        "study",
        records,
        name,
        text,
        machines,
        objective,
        sense,
        tuple(inputs),
        ranking=ranking,
        total=ranking.total,
    )


def design_source(path: Path) -> Source:
    """One design file: its record, its text and the machine."""
    from slides.io.outputs import design_inputs
    from slides.io.readers.designs import load_machine
    from slides.io.readers.yaml_files import read_yaml
    from slides.pipeline import evaluate
    from slides.sweep.cases import design_key
    from slides.sweep.evaluate import flatten
    from slides.sweep.ranking import DEFAULT_OBJECTIVE

    path = Path(path)
    if read_yaml(path).get("kind") == "study":
        raise InputFileError(
            "this is a study file; run slides sweep on it and report its results folder",
            source=str(path),
        )
    m = load_machine(path)
    key = design_key(m)
    rec = flatten(m, evaluate(m)) | {"key": key, "rank": 1}
    text = "\n\n".join(f"# {shown_path(p)}\n{read_text(p)}" for p in design_inputs(path))
    return Source(
        f"Design {m.name}",
        "design",
        [rec],
        shown_path(path),
        text,
        {key: m},
        DEFAULT_OBJECTIVE,
        "min",
        tuple(design_inputs(path)),
    )


def shown_path(path) -> str:
    """A path as the report shows it: relative to the working directory where it lies
    below it, else its file name (never a local absolute path)."""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return p.name


def _max_util(rec: dict):
    vals = [(v, k) for k, v in rec.items() if k.endswith("_utilisation") and v is not None]
    if not vals:
        return None
    v, k = max(vals)
    return f"{v:.2f} ({k.removesuffix('_utilisation').replace('_', ' ', 1)})"


def shown_value(key: str, v) -> str:
    """A ranking value at the precision a user reads: cut-offs to 0.1 Hz, gains to 3
    significant figures, the rest as the ranking writes it."""
    if isinstance(v, float):
        if key.endswith("cutoff_hz"):
            return f"{v:.1f}"
        if key.endswith(("kxp_per_s", "_kvp")):
            return f"{v:.3g}"
        if key.endswith("_hz") or key.endswith("_mm"):
            return f"{v:g}"
    return cell(v)


#: text columns (left-aligned, sorted as text)
TEXT_COLUMNS = ("name", "status", "limited_by", "reason")


def ranking_table(records: list[dict]) -> str:
    """The ranking as a sortable table: a feasible row first, every other row styled as
    what it is (``infeasible``, ``unstable``, ``failed``) with its reason, and kept after
    the feasible ones whichever column sorts (``data-group``)."""
    from slides.sweep.ranking import STATUSES, status_group

    cols = (*COLUMNS, ("reason", "reason"))
    head = "".join(
        f'<th tabindex="0" class="{"t" if k in TEXT_COLUMNS else ""}" aria-sort="none">'
        f"{_esc(t)}</th>"
        for k, t in cols
    )
    groups = {st: i for i, st in enumerate(STATUSES)}
    rows = []
    for r in records:
        g = status_group(r)
        cells = [
            shown_value(k, _max_util(r) if k == "max_utilisation" else r.get(k)) for k, _ in cols
        ]
        rows.append([g, groups[g], cells])
    # the rows travel as JSON and are built once, after DOMContentLoaded (ROWS_JS): a
    # thousand-row table laid out while the page parses held DOMContentLoaded back 0.7-1.2 s
    data = json.dumps({"text": [k in TEXT_COLUMNS for k, _ in cols], "rows": rows})
    return (
        '<p><label for="filter">Filter rows: </label><input id="filter" type="search" '
        'placeholder="e.g. DSC, z:peak, infeasible" size="32"> '
        '<span id="shown-rows"></span></p>'
        f'<div class="scroll"><table class="sortable" id="ranking"><thead><tr>{head}</tr>'
        "</thead><tbody></tbody></table></div>"
        f'<script type="application/json" id="ranking-rows">{_script_text(data)}</script>'
    )


def _script_text(text: str) -> str:
    """``text`` safe inside a ``<script>`` element (no ``</`` to end it early)."""
    return text.replace("</", "<\\/")


def _ranking(records: list[dict], objective: str, sense: str):
    from slides.sweep.ranking import rank

    return rank(records, objective=objective, sense=sense)


def _plot_bytes(draw, name: str) -> bytes:
    with tempfile.TemporaryDirectory(prefix="slides-report-") as tmp:
        return draw(Path(tmp) / name).read_bytes()


def pareto_png(ranking, title: str) -> bytes:
    from slides.io.plots.pareto import pareto_plot

    return _plot_bytes(lambda p: pareto_plot(ranking, p, title=title), "pareto.png")


def bode_png(result) -> bytes:
    from slides.io.plots.bode import bode_machine

    return _plot_bytes(lambda p: bode_machine(result, p), "bode.png")


def utilisation_table(result) -> str:
    from slides.stages.constraints import NAMES

    head = "<th class='t'>check</th>" + "".join(f"<th>{_esc(n)}</th>" for n in result.axes)
    rows = []
    for name in NAMES:
        cells = []
        for a in result.axes.values():
            c = a.constraints.get(name)
            u = c.utilisation
            w = max(0, min(100, round(u * 100)))
            cls = "bar" if c.ok else "bar bad"
            cells.append(f'<td><span class="{cls}" style="width:{w}px"></span>{u:.3f}</td>')
        rows.append(f"<tr><td class='t'>{_esc(name)}</td>{''.join(cells)}</tr>")
    return f"<table class='utilisation'><tr>{head}</tr>{''.join(rows)}</table>"


def explain_section(ex) -> str:
    lb = ex.limited_by
    parts = [f"<p id='limited-by'>{_esc(lb.sentence)}</p><ul>"]
    parts += [f"<li>{_esc(a.sentence)}</li>" for a in lb.axes.values()]
    parts.append("</ul>")
    sens = [s for s in ex.sensitivities if s.elasticity is not None][:SENSITIVITIES]
    parts.append(
        f"<h3>Sensitivities (+-{ex.step:.0%}, re-tuned; top {len(sens)})</h3>"
        "<table class='sortable' id='sensitivities'><thead><tr><th class='t'>field</th>"
        "<th>value (SI)</th><th class='t'>unit</th><th>elasticity</th><th>Hz per +10 %</th>"
        "<th class='t'>smooth</th></tr></thead><tbody>"
    )
    for s in sens:
        parts.append(
            f"<tr><td class='t'>{_esc(s.field)}</td><td>{s.value:.4g}</td>"
            f"<td class='t'>{_esc(s.unit)}</td><td>{s.elasticity:+.3f}</td>"
            f"<td>{s.cutoff_change_hz_per_10pct:+.2f}</td>"
            f"<td class='t'>{'yes' if s.smooth else 'no'}</td></tr>"
        )
    parts.append("</tbody></table><h3>Suggestions (re-evaluated exactly)</h3><ol>")
    for g in ex.suggestions:
        pred = "-" if g.predicted_cutoff_hz is None else f"{g.predicted_cutoff_hz:.2f} Hz"
        parts.append(
            f"<li>{_esc(g.lever)}: {_esc(g.text)}: actual {g.actual_cutoff_hz:.2f} Hz "
            f"({g.gain_hz:+.2f} Hz), predicted {pred}; worst constraint "
            f"{_esc(g.worst_constraint)} {g.max_utilisation:.2f}</li>"
        )
    if not ex.suggestions:
        parts.append("<li>none keeps every constraint</li>")
    parts.append("</ol>")
    return "\n".join(parts)


@dataclass(frozen=True)
class Report:
    """What :func:`write_report` wrote: the file, the cases ranked, the best designs
    shown (names) and the design explained."""

    path: Path
    cases: int
    best: tuple[str, ...]
    explained: str | None

    @property
    def line(self) -> str:
        what = f"explain of {self.explained}" if self.explained else "no design found to explain"
        return (
            f"wrote {self.path}: ranking of {self.cases} case(s), {len(self.best)} best "
            f"design(s) with Bode plots and utilisations, {what}"
        )


def render(src: Source, *, top: int = TOP, fields: str | None = None) -> str:
    """The HTML document of ``src``; ``fields``: the explain summary's field glob."""
    return _render(src, top=top, fields=fields)[0]


def _render(src: Source, *, top: int, fields: str | None) -> tuple[str, list[dict]]:
    import slides
    from slides.analyses.explain import explain
    from slides.fingerprint import model_fingerprint
    from slides.pipeline import evaluate

    ranking = src.ranking or _ranking(src.records, src.objective, src.sense)
    n = ranking.counts
    rows = [*ranking.feasible, *ranking.infeasible, *ranking.unstable, *ranking.failed]
    shown = (
        ""
        if len(rows) == src.count
        else f" The table shows the first {REPORT_ROWS} of each status ({len(rows)} rows);"
        " ranking.csv has every case."
    )
    body = [
        f"<h1>{_esc(src.title)}</h1>",
        f"<p id='model-version'>slides {_esc(slides.__version__)}, model "
        f"{_esc(model_fingerprint())}; {src.count} case(s): "
        f"{n['feasible']} feasible, {n['infeasible']} infeasible, "
        f"{n['unstable']} without a stable tuning, {n['failed']} failed. "
        f"Click a column head to sort.{_esc(shown)}</p>",
        "<h2 id='ranking-h'>Ranking</h2>",
        ranking_table(rows),
        "<h2 id='pareto-h'>Pareto front</h2>",
    ]
    if src.kind == "study":
        body.append(_png(pareto_png(ranking, src.title), "Pareto front"))
    else:
        body.append("<p>One design: no Pareto front.</p>")
    body.append("<h2 id='best-h'>Best designs</h2>")
    best = [r for r in ranking.feasible if r.get("key") in src.machines][:top]
    if not best:
        best = [r for r in src.records if r.get("key") in src.machines][:1]
    if not best:
        body.append("<p>The designs of this ranking were not found (give --study).</p>")
    results = []
    for r in best:
        res = evaluate(src.machines[r["key"]])
        results.append(res)
        body += [
            f"<h3 class='best'>{_esc(r.get('name'))}: machine cut-off "
            f"{_esc(cell(r.get('cutoff_hz')))} Hz</h3>",
            _png(bode_png(res), f"Bode plot of {r.get('name')}"),
            utilisation_table(res),
        ]
    body.append("<h2 id='explain-h'>Explain: the best design</h2>")
    if best:
        body.append(explain_section(explain(src.machines[best[0]["key"]], fields=fields)))
    body += [
        "<h2 id='definition-h'>Study definition</h2>"
        if src.kind == "study"
        else "<h2 id='definition-h'>Design file</h2>",
        f"<p>{_esc(src.definition_name)}</p><pre id='definition'>{_esc(src.definition_text)}</pre>",
    ]
    page = (
        "<!DOCTYPE html>\n<html lang='en'><head><meta charset='utf-8'>"
        f"<title>{_esc(src.title)}</title><script>{ERROR_HOOK}</script>"
        f"<style>{STYLE}</style></head><body>"
        "<div id='js-errors' hidden></div>\n"
        + "\n".join(body)
        + f"\n<script>{ROWS_JS}document.addEventListener('DOMContentLoaded',function(){{"
        f"setTimeout(function(){{{SORT_JS}}},0);}});</script></body></html>\n"
    )
    return page, best


def report_target_inputs(target: Path, *, study: Path | None = None) -> list[Path]:
    """The files a report of ``target`` reads (never a valid ``--out``)."""
    from slides.io.outputs import design_inputs

    target = Path(target)
    if target.is_dir():
        out = [target / "ranking.csv"]
        found = _find_study(target, study)
        return out + ([found] if found is not None else [])
    return design_inputs(target)


def write_report(
    target: Path,
    out: Path,
    *,
    study: Path | None = None,
    fields: str | None = None,
    overwrite: bool = False,
) -> Report:
    """Check ``out`` (``.html``, not an input), build the report of ``target`` (a results
    folder or a design file) and write it atomically; ``fields`` limits the explain
    summary's sensitivities to a glob."""
    from slides.files import atomic_write, check_output

    check_output(
        out,
        what="--out",
        inputs=report_target_inputs(target, study=study),
        suffixes=(".html",),
        overwrite=overwrite,
    )
    from slides.io.outputs import check_plotting

    check_plotting()  # the report embeds plots
    target = Path(target)
    if target.is_dir():
        src = study_source(target, study=study)
    elif target.is_file():
        src = design_source(target)
    else:
        raise InputFileError(
            "not found; expected a results folder (results/<study>) or a design file",
            source=str(target),
        )
    page, best = _render(src, top=TOP, fields=fields)
    path = atomic_write(out, page)
    names = tuple(str(r.get("name")) for r in best)
    return Report(path, src.count, names, names[0] if names else None)
