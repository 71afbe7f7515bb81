"""Study files: generators, couplings, sampling, and one-line errors."""

import pytest

from slides.errors import StudyError
from slides.sweep.study import generate, load_study


def test_shipped_study(configs):
    study, base = load_study(configs / "study-screw-lead.yaml")
    cases = list(generate(study, base))
    assert len(cases) >= 500  # issue 4: at least 500 cases
    assert all(c.machine is not None for c in cases)
    assert len({c.key for c in cases}) == len(cases)  # no case twice
    for c in cases:
        ax = c.machine.axes
        assert ax.x.screw.lead == ax.z.screw.lead  # coupling: equal lead (ch. 4 assumption 7)
        assert ax.z.drive.dsc == ax.x.drive.dsc
        assert 0.016 <= ax.z.screw.diameter <= 0.050 and 0.005 <= ax.z.screw.lead <= 0.020
        assert {ax.z.drive.position_clock, ax.z.drive.speed_clock} in ({500, 8000}, {1000, 16000})
        assert ax.z.controller == "auto"


def test_range_with_units(study_text):
    p = study_text("""
variables:
  - field: axes.x.screw.diameter
    range: {start: 20 mm, stop: 40 mm, num: 5}
""")
    study, base = load_study(p)
    d = sorted({c.machine.axes.x.screw.diameter for c in generate(study, base)})
    assert d == pytest.approx([0.020, 0.025, 0.030, 0.035, 0.040])


def test_sobol_is_seeded(study_text):
    p = study_text("""
sampling: {method: sobol, n: 16, seed: 3}
variables:
  - field: axes.x.screw.diameter
    range: {start: 20 mm, stop: 40 mm, num: 2}
  - field: axes.x.drive.dsc
    values: [false, true]
""")
    study, base = load_study(p)
    a = [c.key for c in generate(study, base)]
    b = [c.key for c in generate(study, base)]
    assert a == b and len(a) == 16
    d = [c.machine.axes.x.screw.diameter for c in generate(study, base)]
    assert min(d) >= 0.020 and max(d) <= 0.040 and len(set(d)) == 16


@pytest.mark.parametrize(
    ("body", "words"),
    [
        (
            "variables:\n  - field: axes.x.screw.diametr\n    values: [20 mm]\n",
            "unknown design field 'axes.x.screw.diametr'; close matches: axes.x.screw.diameter",
        ),
        (
            "variables:\n  - field: axes.x.screw.diameter\n    range: {start: 20 kg, stop: 40 kg, num: 3}\n",
            "wrong dimension",
        ),
        ("variables:\n  - field: axes.x.screw.diameter\n    values: []\n", "empty sweep"),
    ],
)
def test_bad_study_one_line(study_text, body, words):
    p = study_text(body)
    with pytest.raises(StudyError) as info:
        load_study(p)
    line = info.value.line()
    assert str(p) in line and words in line and "\n" not in line


def test_missing_base(tmp_path):
    p = tmp_path / "s.yaml"
    p.write_text(
        "kind: study\nname: s\nbase: nowhere.yaml\nvariables:\n  - field: axes.x.screw.diameter\n    values: [20 mm]\n"
    )
    with pytest.raises(StudyError, match="base design 'nowhere.yaml' not found"):
        load_study(p)


def test_invalid_case_is_a_recorded_failure(study_text):
    # a lead that cannot fit a 16 mm screw is a failed case, not the end of the study
    p = study_text("""
variables:
  - field: [axes.x.screw.diameter, axes.z.screw.diameter]
    values: [16 mm, 32 mm]
  - field: [axes.x.screw.lead, axes.z.screw.lead]
    values: [40 mm]
""")
    study, base = load_study(p)
    cases = list(generate(study, base))
    assert [c.machine is None for c in cases] == [True, False]
    assert "cannot fit" in cases[0].error
