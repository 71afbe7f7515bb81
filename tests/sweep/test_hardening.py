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


# --- a cheap stand-in for the evaluation (the driver, store and ranking are real) --------
#: the keys :func:`fake_batch` evaluated in this process, batch by batch
EVALUATED: list[list[str]] = []


def fake_batch(payloads, *, memory_budget=None):
    """Records of the shape :func:`slides.sweep.evaluate.evaluate_batch` returns, from the
    design alone (no tuning): the driver's, store's and ranking's work, not the physics."""
    EVALUATED.append([k for k, _, _ in payloads])
    out = []
    for key, label, m in payloads:
        z, x = m.axes.z, m.axes.x
        dz, dx, lead = z.screw.diameter * 1e3, x.screw.diameter * 1e3, z.screw.lead * 1e3
        cut = round(40 + dz - 0.5 * dx + lead, 3)
        rec = {
            "name": label,
            "status": "feasible" if dz + dx < 70 else "infeasible",
            "reason": "" if dz + dx < 70 else "z: dn violated",
            "cutoff_hz": cut,
            "z_cutoff_hz": cut,
            "x_cutoff_hz": cut + 1,
            "kxp_per_s": 100.0,
            "kxp_limiting_axis": "z",
            "limited_by": "z:peak",
            "z_diameter_mm": round(dz, 3),
            "x_diameter_mm": round(dx, 3),
            "z_lead_mm": round(lead, 3),
            "x_lead_mm": round(x.screw.lead * 1e3, 3),
            "position_clock_hz": z.drive.position_clock,
            "speed_clock_hz": z.drive.speed_clock,
            "dsc": z.drive.dsc,
            "z_mass_ratio": 0.2,
            "x_mass_ratio": 0.1,
            "z_dn_utilisation": round(dz / 100, 4),
        }
        out.append((key, rec))
    return out


@pytest.fixture
def cheap(monkeypatch):
    """The sweep with :func:`fake_batch` for the evaluation (picklable: pool workers
    forked from this process run it too); the keys evaluated in this process."""
    from slides.sweep import driver

    EVALUATED.clear()
    monkeypatch.setattr(driver, "evaluate_batch", fake_batch)
    return EVALUATED


def grid(n_z: int, n_x: int, n_lead: int) -> str:
    def values(lo, n, step):
        return "[" + ", ".join(f"{lo + step * i:g} mm" for i in range(n)) + "]"

    return (
        "variables:\n"
        f"  - field: axes.z.screw.diameter\n    values: {values(20, n_z, 0.01)}\n"
        f"  - field: axes.x.screw.diameter\n    values: {values(16, n_x, 0.01)}\n"
        f"  - field: [axes.z.screw.lead, axes.x.screw.lead]\n    values: {values(5, n_lead, 0.01)}\n"
    )


# --- item 4: workers are capped at the CPUs this process may use -------------------------
@pytest.fixture
def cpus(monkeypatch, tmp_path):
    """``cpus(affinity, cpu_max)``: pretend this process may run on ``affinity`` CPUs
    under the cgroup v2 quota ``cpu_max`` (None: no cpu.max file)."""
    from slides.sweep import driver

    def set_(affinity: int, cpu_max: str | None):
        root = tmp_path / f"cgroup-{affinity}-{cpu_max}".replace(" ", "_")
        (root / "job").mkdir(parents=True)
        if cpu_max is not None:
            (root / "cpu.max").write_text(cpu_max + "\n")
        (root / "job" / "cpu.max").write_text("max 100000\n")
        (root / "self").write_text("0::/job\n")
        monkeypatch.setattr(driver.os, "sched_getaffinity", lambda pid: set(range(affinity)))
        monkeypatch.setattr(driver, "CGROUP_ROOT", root)
        monkeypatch.setattr(driver, "PROC_CGROUP", root / "self")

    return set_


@pytest.mark.parametrize(
    ("affinity", "cpu_max", "usable"),
    [
        (64, "max 100000", 64),  # no quota: the affinity mask
        (64, "200000 100000", 2),  # a quota of two CPUs' time
        (64, "150000 100000", 1),  # 1.5 CPUs: rounded down
        (64, "50000 100000", 1),  # less than one: still one
        (3, "800000 100000", 3),  # the affinity is smaller
        (6, None, 6),  # no cgroup v2 file
        (6, "garbage", 6),
    ],
)
def test_usable_cpus_reads_affinity_and_the_cgroup_quota(cpus, affinity, cpu_max, usable):
    from slides.sweep.driver import cap_workers, usable_cpus

    cpus(affinity, cpu_max)
    assert usable_cpus() == usable
    assert cap_workers(0) == (min(usable, 8), None)  # the default: one per CPU, at most 8
    n, note = cap_workers(1000, what="--workers")
    assert n == usable and note == (
        f"note: --workers 1000 capped at {usable}, the CPUs this process may use"
    )
    assert cap_workers(1) == (1, None)
    with pytest.raises(SlidesError, match="expected 0"):
        cap_workers(-3)


def test_a_nested_cgroup_quota_counts(cpus, tmp_path):
    from slides.sweep import driver

    cpus(64, "max 100000")
    (driver.CGROUP_ROOT / "job" / "cpu.max").write_text("300000 100000\n")
    assert driver.usable_cpus() == 3


def test_sweep_workers_1000_starts_only_the_usable_cpus(tmp_path, cpus, cheap, monkeypatch):
    from slides.sweep import driver

    cpus(64, "200000 100000")
    started = []
    real = driver.ProcessPoolExecutor

    def pool(**kw):
        started.append(kw["max_workers"])
        return real(**kw)

    monkeypatch.setattr(driver, "ProcessPoolExecutor", pool)
    s = study(tmp_path, "w", grid(2, 2, 2))
    r = invoke("sweep", s, "--results", tmp_path / "res", "--no-progress", "--workers", 1000)
    assert r.exit_code == 0, r.output
    assert "note: --workers 1000 capped at 2, the CPUs this process may use" in r.stderr
    assert started == [2]
    assert "8 cases, 8 evaluated now" in r.stdout


# --- item 2: a full disk is one line; the store stays consistent and the sweep resumes ---
def stored(db: Path) -> dict:
    import sqlite3

    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        assert con.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
        return {k: rec for k, rec in con.execute("SELECT key, record FROM cases")}
    finally:
        con.close()


def test_a_full_disk_mid_sweep_is_one_line_and_the_sweep_resumes(tmp_path, cheap, monkeypatch):
    # SQLite's own "database or disk is full" (SQLITE_FULL): a store allowed a few more
    # pages than it has when the sweep opens it (PRAGMA max_page_count)
    from slides.sweep.store import CaseStore

    s = study(tmp_path, "full", grid(4, 4, 2))  # 32 cases, batches of 8
    res = tmp_path / "res"
    db = res / "full" / "store.sqlite"
    init = CaseStore.__init__

    def small_disk(self, *a, **k):
        init(self, *a, **k)
        (pages,) = self.db.execute("PRAGMA page_count").fetchone()
        self.db.execute(f"PRAGMA max_page_count = {pages + 3}")

    with monkeypatch.context() as m:
        m.setattr(CaseStore, "__init__", small_disk)
        r = invoke("sweep", s, "--results", res, "--no-progress", "-j", 1)
    line = one_error_line(r)
    assert line.startswith(f"error[E123]: {db}: the disk is full (database or disk is full)")
    assert "free space and run the same command again to resume" in line
    kept = stored(db)
    assert 0 < len(kept) < 32 and len(kept) % 8 == 0  # whole batches only
    assert not (res / "full" / "ranking.md").exists()
    first = {k for batch in cheap for k in batch}
    assert set(kept) <= first
    cheap.clear()
    r = invoke("sweep", s, "--results", res, "--no-progress", "-j", 1)
    assert r.exit_code == 0, r.output
    assert f"32 cases, {32 - len(kept)} evaluated now, {len(kept)} from the store" in r.stdout
    again = {k for batch in cheap for k in batch}
    assert not again & set(kept)  # the cases recorded before were not evaluated again
    final = stored(db)
    assert len(final) == 32 and all(final[k] == v for k, v in kept.items())


def test_a_failed_batch_is_rolled_back_whole(tmp_path, cheap, monkeypatch):
    # the insert fails on the 6th case, mid-way through the second batch of 4: its
    # first cases must not stay (one transaction per batch)
    import sqlite3

    from slides.io.studies import collect, run_group
    from slides.sweep.store import CaseStore, StoreFullError

    s = study(tmp_path, "roll", grid(4, 4, 2))
    (g,), _ = collect([s])
    insert, calls = CaseStore._insert, []

    def failing(self, *a):
        calls.append(1)
        if len(calls) == 6:
            raise sqlite3.OperationalError("database or disk is full")
        return insert(self, *a)

    with monkeypatch.context() as m:
        m.setattr(CaseStore, "_insert", failing)
        with pytest.raises(StoreFullError, match="the 4 cases recorded before are kept"):
            run_group(g, tmp_path / "res", progress=False, workers=1, batch=4)
    assert len(stored(tmp_path / "res" / "roll" / "store.sqlite")) == 4
    (g,), _ = collect([s])
    out = run_group(g, tmp_path / "res", progress=False, workers=1, batch=4)
    assert (out.stats.evaluated, out.stats.from_store) == (28, 4)


@pytest.mark.parametrize("where", ["file", "plot"])
def test_no_space_for_the_ranking_files_is_one_line(tmp_path, cheap, monkeypatch, where):
    import errno
    import os

    from slides.io.plots import pareto

    def no_space(*a, **k):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    s = study(tmp_path, "nospace", grid(2, 2, 2))
    res = tmp_path / "res"
    with monkeypatch.context() as m:
        if where == "file":
            m.setattr("slides.files.os.fsync", no_space)
        else:
            m.setattr(pareto, "save_figure", no_space)
        r = invoke("sweep", s, "--results", res, "--no-progress", "-j", 1)
    line = one_error_line(r)
    assert line.startswith(f"error[E130]: {res / 'nospace'}: cannot write the ranking files: ")
    assert "No space left on device" in line and "nothing was replaced" in line
    assert "free space and run the same command again" in line
    assert sorted(p.name for p in (res / "nospace").iterdir()) == [
        "store.sqlite",
        "store.sqlite.lock",
    ]
    r = invoke("sweep", s, "--results", res, "--no-progress", "-j", 1)
    assert r.exit_code == 0 and "8 cases, 0 evaluated now, 8 from the store" in r.stdout
    assert (res / "nospace" / "ranking.md").exists()
