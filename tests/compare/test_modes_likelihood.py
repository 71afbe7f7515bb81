"""The peak likelihood of slides.compare.modes: assignment, missing model peaks, position
consistency, directions.

The model side is given directly (the seen-mode table a model would produce, kept in a
stand-in model's cache), so each case says exactly which modes the model shows where.
"""

from __future__ import annotations

import itertools
import math
from types import SimpleNamespace

import numpy as np
import pytest

from slides.compare import modes as md
from slides.compare.dataset import PeakItem

RES = md.RESOLUTION
SIG = RES / math.sqrt(12.0)  # thesis eq. 3.1: a peak is uniform within one 3.9 Hz line
LIM = math.log(md.PARTNER_RANGE)


def peak(f, *, measurement="5A", axis="z", point="slide", direction="z", pos=0.16, amp=1.0):
    kind = {"slide": "slide", "tool": "tool"}[point]
    return PeakItem(
        source=f"t:{measurement}",
        axis=axis,
        point=point,
        point_kind=kind,
        direction=direction,
        position_label=measurement[-1],
        frequency=float(f),
        amplitude=amp,
        sigma=SIG / f,
        setting=(axis, 0.1, pos) if axis == "z" else (axis, pos, 0.3),
    )


def model(seen: dict, name="z", fmax=2.0e4):
    """A stand-in axis model: ``seen[(point, direction)] = (frequencies, levels, acts)``,
    modes numbered by their order in the union of every frequency given (kept for every
    window the likelihood asks with, :func:`fit`)."""
    allf = sorted({f for fs, _, _ in seen.values() for f in fs})
    cache = {}
    for (point, direction), (fs, levels, acts) in seen.items():
        idx = np.array([allf.index(f) for f in fs], int)
        cache[("seen", point, direction, RES, fmax)] = md.SeenModes(
            idx, np.asarray(fs, float), np.zeros(len(fs)), np.asarray(levels, float), acts
        )
    return SimpleNamespace(name=name, cache=cache)


def fit(peaks, models, fmax=2.0e4):
    lik = md.PeakLikelihood(peaks, resolution=RES, fmax=fmax)
    for m in {id(m): m for m in models.values()}.values():
        for key in [k for k in m.cache if len(k) == 5]:
            m.cache[(*key, lik.windows[m.name])] = m.cache[key]
    out = {}
    for axis in lik.axes:
        out[axis] = lik.axis_fit(axis, models)
    return lik, out


def test_a_peak_at_the_model_mode_pairs_with_it():
    # one measured peak at 121 Hz, the model's mode at 121 Hz: paired, residual 0;
    # 1 % off: ln(1.01) / sigma with sigma = (3.9 / sqrt 12) / f (eq. 3.1)
    for g in (121.0, 121.0 * 1.01):
        p = peak(121.0)
        m = model({("slide", "z"): ([g], [5.0], True)})
        _, out = fit([p], {p.setting: m})
        r = out["z"].residuals[0]
        assert r == pytest.approx(math.log(g / 121.0) / (SIG / 121.0), abs=1e-9)
        (mm,) = out["z"].matches
        assert mm.partner and mm.model_frequency == g and mm.model_mode == 0


def test_an_unmatched_peak_costs_a_20_percent_miss():
    p = peak(300.0)
    m = model({("slide", "z"): ([121.0], [0.1], True)})  # 121 Hz is > 20 % away
    _, out = fit([p], {p.setting: m})
    assert out["z"].residuals[0] == pytest.approx(LIM / (SIG / 300.0))
    assert not out["z"].matches[0].partner


def test_a_model_peak_without_a_measured_partner_costs_the_unmatched_penalty():
    # the spectrum holds peaks at 121 and 910 Hz (lowest amplitude 0.5); the model also
    # shows 306 Hz there: at a level above the lowest picked peak it costs a 20 % miss at
    # 306 Hz, (ln 1.2 / (sigma_line / 306))^2; below it, or outside the table's band
    # (121-910 Hz +- a line), nothing
    ps = [peak(121.0, amp=2.0), peak(910.0, amp=0.5)]
    for level, f_extra, cost in (
        (3.0, 306.0, (LIM * 306.0 / SIG) ** 2),
        (0.2, 306.0, 0.0),
        (3.0, 1500.0, 0.0),
    ):
        fs = sorted([(121.0, 4.0), (f_extra, level), (910.0, 1.0)])
        m = model({("slide", "z"): ([f for f, _ in fs], [lv for _, lv in fs], True)})
        _, out = fit(ps, {ps[0].setting: m})
        a = out["z"]
        assert np.allclose(a.residuals, 0.0)  # both measured peaks paired exactly
        assert a.missing[0] ** 2 == pytest.approx(cost)
        assert len(a.unseen) == (1 if cost else 0)


def test_a_mode_paired_at_one_position_and_missing_at_another_is_charged_there():
    # a track seen at 2 of 3 positions, paired with one model mode shown (loudly) at all
    # three: the third spectrum lacks it and pays the missing-peak term, the others not
    ps = [
        peak(121.0, measurement="5A", pos=0.16),
        peak(306.0, measurement="5A", pos=0.16),
        peak(129.0, measurement="5B", pos=0.288),
        peak(306.0, measurement="5B", pos=0.288),
        peak(145.0, measurement="5C", pos=0.48),
    ]
    models = {}
    for f_ax, pos in ((121.0, 0.16), (129.0, 0.288), (145.0, 0.48)):
        models[("z", 0.1, pos)] = model({("slide", "z"): ([f_ax, 306.0], [5.0, 5.0], True)})
    _, out = fit(ps, models)
    a = out["z"]
    assert np.allclose(a.residuals, 0.0)
    assert [u.source for u in a.unseen] == ["t:5C"]
    assert a.missing.tolist() == pytest.approx([0.0, 0.0, LIM * 306.0 / SIG])


def test_position_consistency_one_model_mode_per_track():
    # two measured modes tracked over three positions, 200 and 260 Hz; the model has
    # modes at 205 and 240 Hz, but at the third position at 232 and 300 Hz. There the
    # nearest model mode of both peaks is 232 Hz (ln(260/232) = 0.114 < ln(300/260) =
    # 0.143): nearest neighbour pairs both with mode 0. The assignment gives each track
    # one mode at every position: 200 Hz -> mode 0, 260 Hz -> mode 1 (300 Hz, within 20 %)
    ps, models = [], {}
    for meas, pos, m0, m1 in (
        ("5A", 0.16, 205.0, 240.0),
        ("5B", 0.288, 205.0, 240.0),
        ("5C", 0.48, 232.0, 300.0),
    ):
        ps += [peak(200.0, measurement=meas, pos=pos), peak(260.0, measurement=meas, pos=pos)]
        models[("z", 0.1, pos)] = model({("slide", "z"): ([m0, m1], [5.0, 5.0], True)})
    _, out = fit(ps, models)
    by = {(m.position_label, m.frequency): m for m in out["z"].matches}
    assert {by[(lab, 200.0)].model_mode for lab in "ABC"} == {0}
    assert {by[(lab, 260.0)].model_mode for lab in "ABC"} == {1}
    assert by[("C", 260.0)].model_frequency == 300.0 and by[("C", 260.0)].partner
    nearest = min((232.0, 300.0), key=lambda g: abs(math.log(g / 260.0)))
    assert nearest == 232.0  # what nearest neighbour would have paired it with


def test_a_peak_off_the_model_directions_needs_a_mode_paired_where_the_model_acts():
    # tool in y (the plant has no y): 306 Hz at the tool in y pairs with the model's feed
    # mode at 306 Hz only where a slide peak in z (a direction the model produces) pairs
    # with that mode at the same slide position
    for corroborated in (True, False):
        ps = [
            peak(121.0, measurement="5A"),
            peak(306.0, point="tool", direction="y", measurement="7A"),
        ]
        if corroborated:
            ps.append(peak(306.0, measurement="5A"))
        m = model(
            {
                ("slide", "z"): ([121.0, 306.0], [5.0, 0.1], True),
                ("tool", "y"): ([121.0, 306.0], [5.0, 9.0], False),
            }
        )
        _, out = fit(ps, {ps[0].setting: m})
        y = next(mm for mm in out["z"].matches if mm.direction == "y")
        assert y.partner is corroborated
        assert bool(y.reason) is (not corroborated)
        if not corroborated:
            assert "a direction no effect of the model acts along" in y.reason
    # a feed-direction model peak is never "missing" from an off-axis spectrum
    assert all(u.direction == "z" for u in out["z"].unseen)


def _brute(cost, unmatched):
    n, k = cost.shape
    best = math.inf
    for cols in itertools.product(range(-1, k), repeat=n):
        used = [c for c in cols if c >= 0]
        if len(used) != len(set(used)):
            continue
        total = sum(unmatched[i] if c < 0 else cost[i, c] for i, c in enumerate(cols))
        best = min(best, total)
    return best


def test_assignment_against_brute_force():
    # 300 random problems up to 4 rows x 5 columns with forbidden pairs: the assignment's
    # total cost equals the brute-force optimum (exact, both are sums of the same numbers)
    rng = np.random.default_rng(7)
    for _ in range(300):
        n, k = rng.integers(1, 5), rng.integers(0, 6)
        cost = rng.uniform(0, 10, (n, k))
        cost[rng.uniform(size=(n, k)) < 0.3] = np.inf
        unmatched = rng.uniform(0, 10, n)
        a = md.assign(cost, unmatched)
        assert len({c for c in a if c >= 0}) == sum(a >= 0)
        total = sum(unmatched[i] if c < 0 else cost[i, c] for i, c in enumerate(a))
        assert total == pytest.approx(_brute(cost, unmatched), rel=1e-12, abs=1e-12)


def test_tracks_follow_a_moving_mode():
    # Table A.5: the z axial mode at 121 / 129 / 145 Hz over z = 160 / 288 / 480 mm is one
    # track; 308 Hz (three positions) and 910 Hz are two more
    f = np.array([121, 910, 129, 910, 145, 308, 910.0])
    rows = np.array([0, 0, 1, 1, 2, 2, 2])
    t = md._tracks(f, rows)
    assert t[0] == t[2] == t[4]
    assert len({t[1], t[3], t[6]}) == 1 and t[5] not in (t[0], t[1])
