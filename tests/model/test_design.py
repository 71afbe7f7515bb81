"""Design schema: units at the edge, bad input as one line, YAML round trip."""

import pytest
import yaml
from hypothesis import given, settings
from hypothesis import strategies as st

from slides.effects.registry import machine_from_data
from slides.errors import EffectError, ValidationError
from slides.io.readers.designs import load_machine, resolve_extends
from slides.io.readers.yaml_files import read_yaml
from slides.io.writers.design import dump_machine
from slides.model.units import to_si


def base_data(configs):
    return resolve_extends(configs / "hembrug100.yaml", read_yaml(configs / "hembrug100.yaml"))


def with_(data, path, value):
    import copy

    d = copy.deepcopy(data)
    node = d
    parts = path.split(".")
    for p in parts[:-1]:
        node = node[p]
    if value is None:
        del node[parts[-1]]
    else:
        node[parts[-1]] = value
    return d


def test_units_accept_si_and_strings():
    assert to_si("32 mm", "m") == pytest.approx(0.032)
    assert to_si(0.032, "m") == 0.032
    assert to_si("8e8", "N/m") == 8e8  # YAML 1.1 reads 8e8 as a string
    assert to_si("8 kHz", "Hz") == 8000
    assert to_si("1 (m/min)/mm", "1/s") == pytest.approx(1000 / 60)
    with pytest.raises(ValueError, match="wrong dimension"):
        to_si("32 kg", "m")


def test_baseline_values(baseline):
    z = baseline.axes.z
    assert z.screw.diameter == pytest.approx(0.032)
    assert z.drive.speed_clock == 8000
    assert z.controller == "auto"


@pytest.mark.parametrize(
    ("path", "value", "field", "words"),
    [
        ("axes.z.screw.diameter", "32 kg", "axes.z.screw.diameter", "wrong dimension"),
        ("axes.z.masses.slide", -3, "axes.z.masses.slide", "at least 1e-06 and at most 1e+06 kg"),
        ("axes.x.stiffness.bearings", 0, "axes.x.stiffness.bearings", "at least 1 and at most"),
        ("axes.z.screw.lead", "80 mm", "axes.z.screw", "cannot fit"),
        ("axes.z.screw.colour", "red", "axes.z.screw.colour", "unknown field"),
        ("axes.z.masses", None, "axes.z.masses", "required"),
        (
            "axes.z.drive",
            {"position_clock": "16 kHz", "speed_clock": "8 kHz"},
            "axes.z.drive",
            "faster",
        ),
        (
            "axes.z.drive",
            {"filters": {"lowpass": {"frequency": "5 kHz"}}},
            "axes.z.drive",
            "Shannon",
        ),
        (
            "axes.z.controller",
            {"kxp": 0, "kvp": 1, "tn": 0.01},
            "axes.z.controller.kxp",
            "greater than 0",
        ),
    ],
)
def test_bad_input_names_field(configs, path, value, field, words):
    with pytest.raises(ValidationError) as info:
        machine_from_data(with_(base_data(configs), path, value), source="d.yaml")
    line = info.value.line()
    assert line.startswith(f"d.yaml: {field}")
    assert words in line
    assert "\n" not in line


def test_unknown_effect_lists_known(configs):
    d = with_(base_data(configs), "effects", {"torsion": "torsion.magic.v9"})
    with pytest.raises(EffectError, match="known for this slot: none"):
        machine_from_data(d)


def test_kxp_in_m_per_min_per_mm(configs):
    d = with_(
        base_data(configs), "axes.z.controller", {"kxp": "3 (m/min)/mm", "kvp": 1.0, "tn": "8 ms"}
    )
    m = machine_from_data(d)
    assert m.axes.z.controller.kxp == pytest.approx(50.0)
    assert m.axes.z.controller.tn == pytest.approx(0.008)


def test_extends_merges(configs):
    m = load_machine(configs / "hembrug100-z40-8-x20-8.yaml")
    assert m.axes.z.screw.diameter == pytest.approx(0.040)
    assert m.axes.x.screw.diameter == pytest.approx(0.020)
    assert m.axes.x.screw.length == pytest.approx(0.64)  # inherited


def test_roundtrip_shipped(configs):
    for p in sorted(configs.glob("hembrug100*.yaml")):
        m = load_machine(p)
        again = machine_from_data(yaml.safe_load(dump_machine(m)))
        assert again == m


@settings(max_examples=40, deadline=None)
@given(
    d=st.floats(0.012, 0.08),
    lead_frac=st.floats(0.1, 1.5),
    slide=st.floats(10, 2000),
    kxp=st.floats(1, 500),
    dsc=st.booleans(),
)
def test_roundtrip_property(configs, d, lead_frac, slide, kxp, dsc):
    data = base_data(configs)
    data = with_(data, "axes.x.screw.diameter", d)
    data = with_(data, "axes.x.screw.lead", d * lead_frac)
    data = with_(data, "axes.x.masses.slide", slide)
    data = with_(data, "axes.x.controller", {"kxp": kxp, "kvp": 1.0, "tn": 0.01})
    data = with_(data, "axes.x.drive", {"dsc": dsc})
    m = machine_from_data(data)
    assert machine_from_data(yaml.safe_load(dump_machine(m))) == m
