"""The comparison figures (issue 25): phases unwrapped and on one branch, a coherence
panel where the data carry coherence, the FRF's unit on the magnitude axis, failing
bands shaded only over the data, each peak at its own measurement's position."""

from __future__ import annotations

import numpy as np

from slides.compare.metrics import Band, BandError, FrfError
from slides.compare.modes import ModeMatch
from slides.io.plots.compare import build_overlay, build_peaks, build_residual
from slides.io.plots.style import problems


def _frf(coherence=True):
    f = np.geomspace(20.0, 2000.0, 300)
    s = 2j * np.pi * f
    wn, z = 2 * np.pi * 300.0, 0.03
    # a response that starts near 180 deg (a sign convention of the sensor): the model
    # just below +180, the measurement 1 deg past it, which np.angle reads as -179
    model = -1e-8 * wn**2 / (s**2 + 2 * z * wn * s + wn**2) * np.exp(-s * 2e-4)
    measured = model * 1.1 * np.exp(1j * (0.02 + 0.05 * np.sin(f / 100)))
    coh = np.clip(0.98 - 0.5 * np.exp(-(((f - 300.0) / 30.0) ** 2)), 0, 1) if coherence else None
    bands = (BandError(Band(10.0, 40.0), 10, 2.5, 3.0, 2.6, True),)  # starts below the data
    return FrfError(
        id="T1",
        input="force_z",
        output="z_slide",
        axis="z",
        x_position=0.02,
        z_position=0.16,
        position_label="A",
        frequency=f,
        measured=measured,
        model=model,
        weight=np.ones(f.size),
        magnitude_db=0.8,
        phase_deg=3.0,
        weighted_db=0.9,
        max_magnitude_db=1.0,
        max_phase_deg=5.0,
        bands=bands,
        unit="m/N",
        coherence=coh,
    )


def test_overlay_phases_on_one_branch_coherence_and_unit():
    fig = build_overlay(_frf())
    assert problems(fig) == []
    am, ap, ac = fig.axes
    assert "dB re 1 m/N" in am.get_ylabel()
    meas, model = (np.asarray(ln.get_ydata(), float) for ln in ap.get_lines()[:2])
    for y in (meas, model):
        assert np.max(np.abs(np.diff(y))) < 180.0  # unwrapped along frequency
    assert abs(np.degrees(np.angle(_frf().measured[0]) - np.angle(_frf().model[0]))) > 300
    assert abs(meas[0] - model[0]) <= 180.0  # one branch at the lowest shared frequency
    assert np.max(np.abs(meas - model)) < 10.0  # and along the band
    assert ac.get_ylabel() == "coherence [-]"
    assert np.allclose(ac.get_lines()[0].get_ydata(), _frf().coherence)


def test_overlay_without_coherence_has_no_coherence_panel():
    fig = build_overlay(_frf(coherence=False))
    assert problems(fig) == [] and len(fig.axes) == 2


def test_residual_bands_are_shaded_only_over_the_data():
    err = _frf()
    fig = build_residual(err)
    assert problems(fig) == []
    for ax in fig.axes:
        x0, x1 = ax.get_xlim()
        assert x0 >= err.frequency[0] * (1 - 1e-9) and x1 <= err.frequency[-1] * (1 + 1e-9)
        spans = [p for p in ax.patches]
        assert spans
        for p in spans:
            # a Rectangle (matplotlib >= 3.9) or a Polygon (earlier), x in data units
            if hasattr(p, "get_width"):
                lo, hi = p.get_x(), p.get_x() + p.get_width()
            else:
                xs = np.asarray(p.get_xy())[:, 0]
                lo, hi = xs.min(), xs.max()
            assert lo >= err.frequency[0] * (1 - 1e-9) and hi <= err.frequency[-1] * (1 + 1e-9)


def test_peaks_sit_at_their_own_measurements_positions():
    matches = [
        ModeMatch(
            source=f"t:{i}",
            axis="x",
            point="x_slide",
            direction="x",
            position_label=lab,
            x_position=xp,
            z_position=0.16,
            frequency=fr,
            amplitude=None,
            model_frequency=fr * 0.97 if i % 2 else None,
            model_amplitude=None,
            partner=bool(i % 2),
        )
        for i, (lab, xp, fr) in enumerate(
            (
                ("A", 0.02, 200.0),
                ("B", 0.04, 201.0),
                ("C", 0.088, 203.0),
                ("D", 0.19, 205.0),
                ("A", 0.02, 370.0),
                ("D", 0.19, 372.0),
            )
        )
    ]
    fig = build_peaks(matches)
    assert problems(fig) == []
    measured = fig.axes[0].get_lines()[0]
    assert np.allclose(measured.get_xdata(), [m.x_position * 1e3 for m in matches])
    assert np.allclose(measured.get_ydata(), [m.frequency for m in matches])
