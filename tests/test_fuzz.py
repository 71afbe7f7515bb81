"""Issue 10 "Fuzzing": hostile designs, studies, manifests and random bytes, zero tracebacks.

Hypothesis generates files of a valid structure with hostile values (negative, zero,
huge, NaN strings, wrong units, angles, unicode, nested garbage) and files of random
bytes, and feeds them through the loaders (:func:`slides.io.readers.designs.load_machine`,
:func:`slides.io.readers.study.load_study` and its generator,
:func:`slides.io.readers.manifest.load_measurements`) and through ``slides run``. Every
outcome must be a result or one :class:`~slides.errors.SlidesError` line; the CLI must
exit 0, 2 or 3, and on an error print exactly one ``error[...]`` line.

The runs are derandomized (the same examples every time, no example database) and
small, so CI is reproducible and fast. Each counterexample found while writing this
file is pinned with ``@example``.
"""

from __future__ import annotations

import copy
import functools
import itertools
import tempfile
import typing
from pathlib import Path

import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st
from typer.testing import CliRunner

from slides.cli import app
from slides.errors import SlidesError
from slides.io.readers.designs import load_machine, resolve_extends
from slides.io.readers.manifest import load_measurements
from slides.io.readers.study import load_study
from slides.io.readers.yaml_files import read_yaml
from slides.model.quantities import QUANTITIES
from slides.model.units import to_si
from slides.sweep.study import field_paths, generate, unit_of

ROOT = Path(__file__).resolve().parents[1]
BASE = ROOT / "configs" / "hembrug100.yaml"
BASE_DATA = resolve_extends(BASE, read_yaml(BASE))

FUZZ = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    database=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)

# --------------------------------------------------------------------------- hostile values

NASTY_STRINGS = [
    "nan", "NaN m", ".nan", "inf", "-inf mm", "1e999 m", "1e300 m", "-1e300", "1e-320 m",
    "32 kg", "32 rad", "50 Hz", "3000 rpm", "30000 rpm", "1 GHz", "600 Hz", "8000.000001 Hz",
    "0", "-0.0", "-1", "", " ", "µm", "5 µm", "1/0", "10 m/0", "m", "2**1000 m", "0x10",
    "1_000", "(", "[]", "{}", "true", "null", "~", "1 degC", "1 dB", "3 %", "1j m", "९ m",
    "１ m", "🦀", "\u202e1 m", "a" * 300, "1" * 400 + " m", "1 m m", "1 m/s/s/s", "8e8",
    ".5 kN", "5.", "1e", "e5", "N/m", "1 rev", "90 deg", "1 (m/min)/mm", "8 kHz",
    "1 N*m*s", "1 N*m/rad", "auto", "none", "fixed-free", "first_order", "{a: 1}",
]  # fmt: skip

_text = st.text(st.characters(blacklist_categories=("Cs",)), max_size=20)
_scalar = st.one_of(
    st.sampled_from(NASTY_STRINGS),
    st.floats(allow_nan=True, allow_infinity=True),
    st.integers(min_value=-(10**400), max_value=10**400),
    st.integers(min_value=-3, max_value=20),
    st.booleans(),
    st.none(),
    _text,
)
#: a scalar or nested garbage (lists and mappings of scalars)
HOSTILE = st.recursive(
    _scalar,
    lambda inner: st.one_of(
        st.lists(inner, max_size=3),
        st.dictionaries(_text | st.sampled_from(["x", "z"]), inner, max_size=3),
    ),
    max_leaves=6,
)
#: a quantity-like value: mostly strings with units, sometimes anything
QUANTITY = st.one_of(
    st.sampled_from(NASTY_STRINGS),
    st.builds(
        lambda x, u: f"{x} {u}",
        st.floats(allow_nan=True, allow_infinity=True) | st.integers(-(10**6), 10**6),
        st.sampled_from(["mm", "m", "kg", "Hz", "kHz", "rpm", "rad/s", "deg", "s", "N/m", ""]),
    ),
    HOSTILE,
)


def _leaves(d, prefix=""):
    for k, v in d.items():
        if isinstance(v, dict) and v:
            yield from _leaves(v, f"{prefix}{k}.")
        else:
            yield f"{prefix}{k}"


DESIGN_PATHS = sorted(set(_leaves(BASE_DATA)) | set(field_paths()))


def _put(data: dict, path: str, value) -> dict:
    node = data
    parts = path.split(".")
    for p in parts[:-1]:
        if not isinstance(node.get(p), dict):
            node[p] = {}
        node = node[p]
    node[parts[-1]] = value
    return data


def _dump(path: Path, data) -> Path:
    path.write_text(yaml.safe_dump(data, allow_unicode=True, sort_keys=False), encoding="utf-8")
    return path


def _one_line(exc: SlidesError) -> None:
    line = exc.line()
    assert line.strip() and "\n" not in line, line
    assert exc.exit_code in (2, 3), exc


def _outcome(fn, *args):
    """Call ``fn``: a result, or one SlidesError line; anything else fails the test."""
    try:
        return fn(*args)
    except SlidesError as exc:
        _one_line(exc)
        return None


FIELDS = field_paths()


def _bounds(info) -> tuple[float, float]:
    """The SI range of a numeric field (its UnitTag, else its Field constraints)."""
    tag = unit_of(info)
    b = dict(tag.bounds) if tag is not None else {}
    metas = [*info.metadata]
    for a in typing.get_args(info.annotation):
        metas += [m for x in typing.get_args(a) for m in getattr(x, "metadata", ())]
    for m in metas:
        for k in ("gt", "ge", "lt", "le"):
            if getattr(m, k, None) is not None:
                b.setdefault(k, float(getattr(m, k)))
    lo = b.get("ge", b.get("gt", 0.0))
    hi = b.get("le", b.get("lt", 1e6))
    return lo, hi


def _literals(annotation) -> list:
    if typing.get_origin(annotation) is typing.Literal:
        return list(typing.get_args(annotation))
    return [x for a in typing.get_args(annotation) for x in _literals(a)]


@functools.cache
def field_value(path: str) -> st.SearchStrategy:
    """A value for design field ``path``: often valid (in range, with units), else hostile."""
    info = FIELDS.get(path)
    if info is None:
        return HOSTILE
    tag = unit_of(info)
    options = [HOSTILE]
    if tag is not None or float in (info.annotation, *typing.get_args(info.annotation)):
        lo, hi = _bounds(info)
        x = st.floats(lo, hi) | st.sampled_from([lo, hi])
        options.append(x)
        if tag is not None:
            options.append(x.map(lambda v, u=tag.unit: f"{v!r} {u}"))
            if tag.rotation:  # the same value as a frequency or a rotation rate (item 3)
                other = "rpm" if tag.unit == "Hz" else "Hz"
                options.append(
                    x.map(lambda v, u=tag.unit, o=other: f"{to_si(f'{v!r} {u}', o)!r} {o}")
                )
    if info.annotation is bool:
        options.append(st.booleans())
    if _literals(info.annotation):
        options.append(st.sampled_from(_literals(info.annotation)))
    return st.one_of(*options)


MUTATIONS = st.lists(
    st.sampled_from(DESIGN_PATHS).flatmap(lambda p: st.tuples(st.just(p), field_value(p))),
    min_size=1,
    max_size=4,
)


def _mutated(mutations) -> dict:
    data = copy.deepcopy(BASE_DATA)
    for path, value in mutations:
        _put(data, path, value)
    return data


# --------------------------------------------------------------------------- designs


@FUZZ
@given(mutations=MUTATIONS)
@example(mutations=[("axes.z.screw.diameter", "1e300 m")])
@example(mutations=[("axes.z.masses.slide", 10**400)])  # an int beyond the float range
@example(mutations=[("axes.z.drive.speed_clock", "1 GHz")])
@example(mutations=[("axes.x.drive", {"position_clock": "600 Hz", "speed_clock": "8 kHz"})])
@example(mutations=[("axes.z.constraints.critical_speed.max_screw_speed", "50 Hz")])
@example(mutations=[("axes.z.screw.diameter", "2**1000 m")])
@example(mutations=[("name", "a/b")])
@example(mutations=[("effects", {"torsion": {"name": "torsion.coupled_screw.v1", "params": []}})])
def test_fuzz_design_loader(mutations):
    with tempfile.TemporaryDirectory() as tmp:
        _outcome(load_machine, _dump(Path(tmp) / "d.yaml", _mutated(mutations)))


@FUZZ
@given(blob=st.binary(max_size=600))
@example(blob=b"name: a\ndescription: \xb5m\n")  # Latin-1 micro sign (item 2)
@example(blob=b"\xff\xfe" + "name: a\n".encode("utf-16-le"))  # UTF-16
@example(blob=b"[" * 500 + b"]" * 500)  # nested too deeply for the YAML composer
@example(blob=b"a: 1\na: 2\n")  # a duplicate key (item 11)
@example(blob=b"kind: study\n")
@example(blob=b"kind: measurements\nname: x\n")
@example(blob=b"- 1\n- 2\n")
@example(blob=b"extends: extends.yaml\n")  # itself: a cycle
def test_fuzz_random_bytes_through_every_loader(blob):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "extends.yaml"
        p.write_bytes(blob)
        _outcome(load_machine, p)
        _outcome(load_study, p)
        _outcome(load_measurements, p)


@FUZZ
@given(text=st.text(max_size=300))
@example(text="a: !!python/object:os.system ls\n")  # not a safe tag
@example(text="a: &x [*x]\n")  # a recursive alias
@example(text="? [a, b]\n: 1\n")  # an unhashable key
@example(text="name: x\naxes: {x: &a {screw: 1}, z: *a}\n")
def test_fuzz_random_yaml_text(text):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "d.yaml"
        try:
            p.write_text(text, encoding="utf-8")
        except UnicodeEncodeError:  # a lone surrogate: not a file a user can write
            return
        _outcome(load_machine, p)
        _outcome(load_study, p)


# --------------------------------------------------------------------------- studies

_field = st.sampled_from(DESIGN_PATHS) | st.sampled_from(["axes.x.screw", "axes.z.drive"])


def _mostly(valid: st.SearchStrategy, hostile: st.SearchStrategy = HOSTILE) -> st.SearchStrategy:
    """Mostly ``valid``, sometimes ``hostile``: a deep structure needs many valid parts to
    reach the code behind its first check."""
    return st.integers(0, 7).flatmap(lambda i: valid if i else hostile)


def _variable_for(path: str) -> st.SearchStrategy:
    v = field_value(path)
    rng = st.fixed_dictionaries(
        {"start": v, "stop": v},
        optional={"num": _mostly(st.integers(1, 6)), "step": _mostly(v, QUANTITY)},
    )
    fields = st.just(path) | st.just([path, path.replace("axes.x.", "axes.z.")])
    return st.one_of(
        st.fixed_dictionaries({"field": fields, "values": st.lists(v, min_size=1, max_size=4)}),
        st.fixed_dictionaries({"field": fields, "range": rng}),
        st.fixed_dictionaries(
            {"field": fields}, optional={"values": HOSTILE, "range": HOSTILE, "name": HOSTILE}
        ),
    )


_leaf_paths = [p for p in DESIGN_PATHS if p in FIELDS and FIELDS[p] is not None]
_variable = _mostly(
    st.sampled_from(_leaf_paths).flatmap(_variable_for),
    st.fixed_dictionaries(
        {"field": _field | st.lists(_field, max_size=3) | HOSTILE},
        optional={"values": st.lists(HOSTILE, max_size=4) | HOSTILE, "range": HOSTILE},
    ),
)
STUDY = st.fixed_dictionaries(
    {
        "kind": st.just("study"),
        "name": _mostly(st.sampled_from(["s", "s-1.x"])),
        "base": _mostly(
            st.sampled_from([str(BASE), "hembrug100.yaml"]),
            st.just("nowhere.yaml") | st.builds(_mutated, MUTATIONS) | HOSTILE,
        ),
        "variables": _mostly(st.lists(_variable, min_size=1, max_size=3)),
    },
    optional={
        "couplings": _mostly(
            st.lists(st.fixed_dictionaries({"equal": st.lists(_field, max_size=3)}), max_size=2)
        ),
        "sampling": _mostly(
            st.fixed_dictionaries(
                {"method": _mostly(st.sampled_from(["grid", "sobol", "lhs"]))},
                optional={"n": _mostly(st.integers(1, 16)), "seed": _mostly(st.integers(0, 9))},
            )
        ),
        "pareto": _mostly(
            st.fixed_dictionaries(
                {},
                optional={
                    "objective": _mostly(st.sampled_from(["screw_diameter_sum_mm", "cutoff_hz"])),
                    "sense": _mostly(st.sampled_from(["min", "max"])),
                },
            )
        ),
        "search": _mostly(st.fixed_dictionaries({}, optional={"maxiter": HOSTILE, "tol": HOSTILE})),
    },
)

X_DIAMETER = {"field": "axes.x.screw.diameter"}


def _study_cases(path: Path):
    study, base = load_study(path)
    return list(itertools.islice(generate(study, base, source=str(path)), 20))


@FUZZ
@given(study=STUDY)
@example(
    study={
        "kind": "study",
        "name": "s",
        "base": str(BASE),
        "variables": [{**X_DIAMETER, "range": {"start": "20 mm", "stop": "50 mm", "step": "5 kg"}}],
    }
)
@example(
    study={
        "kind": "study",
        "name": "s",
        "base": str(BASE),
        "variables": [
            {**X_DIAMETER, "range": {"start": "20 mm", "stop": "50 mm", "step": "1e-300 mm"}}
        ],
    }
)
@example(
    study={
        "kind": "study",
        "name": "s",
        "base": str(BASE),
        "variables": [{**X_DIAMETER, "range": {"start": "nan mm", "stop": "50 mm", "num": 3}}],
    }
)
@example(
    study={
        "kind": "study",
        "name": "s",
        "base": str(BASE),
        "variables": [{**X_DIAMETER, "range": {"start": True, "stop": "50 mm", "num": 3}}],
    }
)
@example(
    study={
        "kind": "study",
        "name": "s",
        "base": str(BASE),
        "variables": [
            {
                "field": "axes.x.constraints.safety_factor",
                "range": {"start": "1 m", "stop": 2, "num": 2},
            }
        ],
    }
)
@example(
    study={
        "kind": "study",
        "name": "s",
        "base": str(BASE),
        "variables": [
            {
                "field": "axes.x.drive",
                "values": [{"position_clock": "600 Hz", "speed_clock": "8 kHz"}],
            }
        ],
    }
)
@example(
    study={
        "kind": "study",
        "name": "s",
        "base": str(BASE),
        "sampling": {"method": "sobol", "n": 8},
        "variables": [{**X_DIAMETER, "range": {"start": "20 mm", "stop": "5 s", "num": 2}}],
    }
)
@example(study={"kind": "study", "name": "s", "base": {"name": "x"}, "variables": [X_DIAMETER]})
@example(
    study={
        "kind": "study",
        "name": "s",
        "base": str(BASE),
        "variables": [{"field": "axes.z.controller.kvp", "values": [6.0]}],
    }
)  # into "auto": AttributeError
def test_fuzz_study_loader_and_generator(study):  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        (Path(tmp) / "hembrug100.yaml").write_text(BASE.read_text())
        _outcome(_study_cases, _dump(Path(tmp) / "s.yaml", study))


# --------------------------------------------------------------------------- manifests

_quantity_name = _mostly(st.sampled_from(sorted(QUANTITIES)))
_unit = _mostly(
    st.sampled_from(
        ["(m/s^2)/(N*m)", "(mm/s^2)/(N*m)", "(rad/s)/(N*m)", "m/rad", "mm/rev", "1", "dB",
         "rpm/(N*m)", "m", "", "N*m", "rad/s", "Hz", "rpm", "degC", "1/0", "mm", "kHz"]
    )
)  # fmt: skip
_file = _mostly(st.sampled_from(["f.csv", "t.csv", "p.csv", "m.csv", "f.uff"]),
                st.sampled_from(["none.csv", "/abs.csv", "x.txt", ""]) | HOSTILE)  # fmt: skip
#: (input, output, unit) triples that fit, so an entry often passes the manifest checks
_PAIRS = [
    ("motor_torque", "slide_acceleration", "(mm/s^2)/(N*m)"),
    ("motor_torque", "motor_speed", "(rad/s)/(N*m)"),
    ("motor_angle", "slide_position", "mm/rev"),
    ("position_setpoint", "slide_position", "1"),
]
_position = _mostly(st.sampled_from(["0 mm", "20 mm", "160 mm", 0.1]), QUANTITY)


def _frf_for(pair) -> st.SearchStrategy:
    inp, out, unit = pair
    spec = {
        "id": _mostly(st.sampled_from(["a", "b"])),
        "file": _file,
        "input": _mostly(st.just(inp), _quantity_name),
        "output": _mostly(st.just(out), _quantity_name),
        "axis": _mostly(st.sampled_from(["x", "z"])),
        "x_position": _position,
        "z_position": _position,
    }
    trace = st.fixed_dictionaries(
        {
            "sample_rate": _mostly(st.sampled_from(["1 kHz", 1000.0, "60000 rpm"]), QUANTITY),
            "input_unit": _mostly(st.just(QUANTITIES[inp]), _unit),
            "output_unit": _mostly(st.just(QUANTITIES[out]), _unit),
        },
        optional={
            "segment_length": _mostly(st.sampled_from([16, 32, 64])),
            "overlap": _mostly(st.sampled_from([0.0, 0.5])),
            "window": st.sampled_from(["hann", "flattop", "bogus"]),
        },
    )
    return st.one_of(
        st.fixed_dictionaries({**spec, "unit": _mostly(st.just(unit), _unit)},
                              optional={"dataset": _mostly(st.integers(0, 3))}),
        st.fixed_dictionaries({**spec, "time_series": _mostly(trace)}),
    )  # fmt: skip


_frf = st.sampled_from(_PAIRS).flatmap(_frf_for)
MANIFEST = st.fixed_dictionaries(
    {"kind": st.just("measurements"), "name": _mostly(st.just("rig"))},
    optional={
        "machine": _mostly(st.sampled_from(["d.yaml", "none.yaml"])),
        "travel": _mostly(
            st.fixed_dictionaries(
                {},
                optional={
                    "x": _mostly(st.just(["0 mm", "200 mm"])),
                    "z": _mostly(st.just(["0 mm", "500 mm"])),
                },
            )
        ),
        "frfs": _mostly(st.lists(_frf, max_size=2)),
        "peak_tables": _mostly(
            st.lists(
                st.fixed_dictionaries(
                    {"id": st.just("p"), "file": _file, "amplitude_unit": _unit},
                    optional={"position_unit": _unit, "frequency_unit": _unit, "points": HOSTILE},
                ),
                max_size=1,
            )
        ),
        "mode_tables": _mostly(
            st.lists(
                st.fixed_dictionaries(
                    {"id": st.just("m"), "file": _file}, optional={"frequency_unit": _unit}
                ),
                max_size=1,
            )
        ),
    },
)
_cell = st.sampled_from(
    ["1", "-1", "0", "10", "20", "0.5", "2", "nan", "inf", "1e308", "1e-320", "", "abc", '"', "µ",
     "x", "z", "y", "A", "tool_tip", "x_slide_near_nut", "torsional_1"]
)  # fmt: skip
_columns = st.sampled_from(
    [
        ["frequency_hz", "real", "imag", "coherence"],
        ["frequency_hz", "magnitude", "phase_deg"],
        ["time_s", "input", "output"],
        ["input", "output"],
        ["mode", "axis", "experimental_hz", "theoretical_hz"],
        ["series", "measurement", "excitation_motor", "measurement_point", "direction",
         "position", "x_position_mm", "z_position_mm", "frequency_hz", "amplitude_mm_s2_per_Nm"],
    ]
)  # fmt: skip
_number = st.floats(-1e3, 1e3).map(repr) | st.integers(0, 100).map(str)
_row = _mostly(st.lists(_number, min_size=2, max_size=4), st.lists(_cell, min_size=1, max_size=10))
CSV = _mostly(
    st.builds(
        lambda cols, rows: "\n".join([",".join(cols)] + [",".join(r) for r in rows]) + "\n",
        _columns,
        st.lists(_row, max_size=80),
    ),
    st.binary(max_size=200),
)


def _measure(folder: Path, manifest: dict, files: dict) -> None:
    for name, content in files.items():
        p = folder / name
        p.write_bytes(content if isinstance(content, bytes) else content.encode("utf-8"))
    (folder / "d.yaml").write_text(BASE.read_text())
    _outcome(load_measurements, _dump(folder / "manifest.yaml", manifest))


_GOOD_TRACE = "input,output\n" + "".join(f"{(i * 7) % 5},{(i * 3) % 7}\n" for i in range(64))


@FUZZ
@given(
    manifest=MANIFEST,
    csvs=st.fixed_dictionaries({n: CSV for n in ("f.csv", "t.csv", "p.csv", "m.csv", "f.uff")}),
)
@example(
    manifest={
        "kind": "measurements",
        "name": "rig",
        "frfs": [
            {
                "id": "a",
                "file": "t.csv",
                "input": "motor_torque",
                "output": "motor_speed",
                "axis": "x",
                "x_position": "0 mm",
                "z_position": "0 mm",
                "time_series": {
                    "sample_rate": "1 kHz",
                    "input_unit": "N*m",
                    "output_unit": "rpm",
                    "segment_length": 64,
                },
            }
        ],
    },
    csvs={"f.csv": "", "t.csv": _GOOD_TRACE, "p.csv": "", "m.csv": "", "f.uff": b""},
)
@example(
    manifest={
        "kind": "measurements",
        "name": "rig",
        "frfs": [
            {
                "id": "a",
                "file": "t.csv",
                "input": "motor_torque",
                "output": "motor_speed",
                "axis": "x",
                "x_position": "0 mm",
                "z_position": "0 mm",
                "time_series": {
                    "sample_rate": "1e-300 Hz",
                    "input_unit": "N*m",
                    "output_unit": "1",
                    "segment_length": 10**30,
                },
            }
        ],
    },
    csvs={"f.csv": "", "t.csv": _GOOD_TRACE, "p.csv": "", "m.csv": "", "f.uff": b""},
)
@example(
    manifest={
        "kind": "measurements",
        "name": "rig",
        "frfs": [
            {
                "id": "a",
                "file": "f.csv",
                "input": "motor_torque",
                "output": "slide_acceleration",
                "unit": "(m/s^2)/(N*m)",
                "axis": "z",
                "x_position": 1e300,
                "z_position": "0 mm",
            }
        ],
    },
    csvs={
        "f.csv": "frequency_hz,real,imag\n1,1e308,1e308\n2,1,1\n",
        "t.csv": "",
        "p.csv": "",
        "m.csv": "",
        "f.uff": b"",
    },
)
@example(
    manifest={"kind": "measurements", "name": "rig", "mode_tables": [{"id": "m", "file": "m.csv"}]},
    csvs={
        "f.csv": "",
        "t.csv": "",
        "p.csv": "",
        "m.csv": 'mode,axis,experimental_hz\n"a,x,1\n',
        "f.uff": b"",
    },
)
def test_fuzz_manifest_loader(manifest, csvs):  # fmt: skip
    with tempfile.TemporaryDirectory() as tmp:
        _measure(Path(tmp), manifest, csvs)


# --------------------------------------------------------------------------- slides run

runner = CliRunner()


def _run_file(path: Path) -> None:
    r = runner.invoke(app, ["run", str(path), "--json"])
    assert r.exit_code in (0, 2, 3), (r.exit_code, r.output, r.exception)
    assert r.exception is None or isinstance(r.exception, SystemExit), repr(r.exception)
    assert "Traceback" not in r.output
    if r.exit_code != 0:
        lines = r.stderr.strip().splitlines()
        assert len(lines) == 1 and lines[0].startswith("error["), r.stderr


RUN_MUTATIONS = st.lists(
    st.sampled_from(DESIGN_PATHS).flatmap(lambda p: st.tuples(st.just(p), field_value(p))),
    min_size=1,
    max_size=2,
)


@settings(FUZZ, max_examples=30)
@given(mutations=RUN_MUTATIONS)
@example(mutations=[("axes.z.drive", {"position_clock": "600 Hz", "speed_clock": "8 kHz"})])
@example(mutations=[("axes.z.screw.diameter", "1e300 m")])
@example(mutations=[("axes.z.controller", {"kxp": 1e-300, "kvp": 1e-300, "tn": 1e-300})])
@example(mutations=[("axes.x.stiffness.nut.stiffness", 1.0), ("axes.x.masses.nut", 1e6)])
def test_fuzz_slides_run(mutations):
    with tempfile.TemporaryDirectory() as tmp:
        _run_file(_dump(Path(tmp) / "d.yaml", _mutated(mutations)))


@settings(FUZZ, max_examples=20)
@given(blob=st.binary(max_size=300))
@example(blob="name: a\ndescription: \xb5m\n".encode("latin-1"))
def test_fuzz_slides_run_random_bytes(blob):
    with tempfile.TemporaryDirectory() as tmp:
        p = Path(tmp) / "d.yaml"
        p.write_bytes(blob)
        _run_file(p)
