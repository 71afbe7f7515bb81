"""Where the misfit lives, before any effect is tried: the residual's signature.

From the model's FRFs against the measured ones (:class:`~slides.compare.residuals.Evaluation`)
and the model's own poles and zeros, without fitting any effect:

* **bands** -- the excess ``chi^2 - 2 n`` of every FRF in 1/6-octave bands (a right
  model leaves one sigma^2 per residual, two residuals per point);
* **phase slopes** -- per FRF with a drive sensor in it, the weighted least-squares
  slope of the phase error against frequency: a dead time ``tau`` on a signal is
  ``e^{-j w tau}``, a phase error growing linearly with frequency at unchanged
  magnitude (:class:`PhaseSlope`);
* **residual modes** -- the model-free sparse modal fit of the measured/model ratio
  (:mod:`slides.compare.sparse_modes`, cvxpy) of every FRF with a significant excess,
  merged across FRFs and positions into :class:`Feature` s: frequency at each position
  (does it move with the slide?), damping, which signals show it and how strongly
  (the collocated motor FRF, the linear encoder, the tool), whether a model pole or
  zero sits near it (a model mode at the wrong frequency) or none does (a mode the
  model lacks).

Signals are compared per motor torque: where a data set has the slide per motor angle
(a ratio of two FRFs, whose poles are the motor FRF's anti-resonances) and the motor
speed per torque at the same position, the slide per torque is formed from the two
measurements for this analysis only (the fits use the measured FRFs as they are).

A :class:`Feature` is what a candidate effect must remove to be credited with it
(:mod:`.scoring`), and what is reported as unexplained when none does.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from slides.compare import sparse_modes as sm
from slides.compare.dataset import Dataset, FrfItem
from slides.compare.diagnose.parallel import map_calls
from slides.compare.residuals import Evaluation

#: Which signal a measured output is, for "where does the residual live".
SIGNALS = ("motor", "slide", "tool")

#: Outputs read by a drive sensor (a dead time there is a phase slope): motor encoder
#: ("speed") or linear encoder ("position").
SENSOR_OF = {
    "motor_angle": "speed",
    "motor_speed": "speed",
    "slide_position": "position",
    "slide_velocity": "position",
    "position_error": "position",
}

#: A band (or a feature) is significant when its excess is this many standard
#: deviations of a right model's chi^2 (sqrt(4 n) for 2 n residuals) above zero ...
BAND_SIGMAS = 5.0
#: ... and its chi^2 is this factor above the noise floor (robust to a sigma estimate
#: off by tens of per cent).
BAND_RATIO = 1.5

#: A phase slope is a dead time only when it removes this share of the FRF's excess
#: chi^2 (a dead time explains all of it; a missing mode's 180 deg phase step only part) ...
SLOPE_SHARE = 0.75
#: ... while the magnitude carries less than this share of it ...
MAGNITUDE_SHARE = 0.25
#: ... and no accelerometer FRF (no drive sensor) shows a slope this close to it [-].
STRUCTURAL_SLOPE = 0.5

#: Residual modes of different FRFs at one position are one feature within this
#: relative frequency distance; across positions a feature may move by up to
#: :data:`MOVE_RANGE`.
MERGE_TOLERANCE = 0.08
MOVE_RANGE = 0.30
#: A model pole or zero this close (relative) makes a feature a "shift" of a model mode.
NEAR_MODEL = 0.25


def signal_of(output: str) -> str:
    """``"motor"``, ``"slide"``, ``"tool"`` or ``"other"`` for a measured output."""
    if output.startswith("motor_"):
        return "motor"
    if output.startswith("slide_") or output == "position_error":
        return "slide"
    if output.startswith("tool_"):
        return "tool"
    return "other"


def excess(item: FrfItem, error: np.ndarray, lo: float, hi: float) -> tuple[float, int]:
    """``(chi^2 - 2 n, n)`` of an FRF's points in ``[lo, hi)`` [Hz]."""
    f = item.frequency
    sel = (f >= lo) & (f < hi)
    n = int(sel.sum())
    if n == 0:
        return 0.0, 0
    chi = float(np.sum((np.abs(error[sel]) / item.sigma[sel]) ** 2))
    return chi - 2 * n, n


def significant(exc: float, n: int) -> bool:
    """Whether an excess over ``n`` points is beyond noise (:data:`BAND_SIGMAS`, :data:`BAND_RATIO`)."""
    if n == 0:
        return False
    return exc > BAND_SIGMAS * math.sqrt(4 * n) and exc + 2 * n > BAND_RATIO * 2 * n


@dataclass(frozen=True)
class PhaseSlope:
    """The phase error of one FRF as a dead time.

    Attributes
    ----------
    frf : str
        FRF id.
    sensor_in, sensor_out : str or None
        Drive sensor of the input (``motor_angle`` in: the motor encoder) and output.
    tau : float
        Fitted slope as a delay of the measurement against the model [s]: the measured
        phase lags the model's by ``w tau``.
    sigma : float
        Its standard deviation [s].
    share : float
        Share of the FRF's excess chi^2 that the slope removes [-].
    """

    frf: str
    sensor_in: str | None
    sensor_out: str | None
    tau: float
    sigma: float
    share: float

    @property
    def significant(self) -> bool:
        return abs(self.tau) > 5 * self.sigma and self.share >= SLOPE_SHARE


def phase_slope(item: FrfItem, error: np.ndarray) -> PhaseSlope:
    """Weighted least-squares slope of ``Im ln(M / H)`` against ``w`` (through 0)."""
    w = 2 * np.pi * item.frequency
    wt = 1.0 / item.sigma**2
    # the residual's phase is wrapped to (-pi, pi]; a dead time of 1 ms is 12 rad at 2 kHz
    im = np.unwrap(error.imag)
    im = im - 2 * np.pi * np.round(im[0] / (2 * np.pi))
    a = float(np.sum(wt * w * w))
    tau = float(np.sum(wt * w * im)) / a
    sigma = 1.0 / math.sqrt(a)
    before = float(np.sum(wt * np.abs(error) ** 2))
    after = float(np.sum(wt * (error.real**2 + np.angle(np.exp(1j * (im - w * tau))) ** 2)))
    exc = before - 2 * w.size
    share = (before - after) / exc if exc > 0 else 0.0
    # a dead time leaves the magnitude alone: a misfit mostly in magnitude (a missing
    # mode's phase also grows across its band) is not one
    magnitude = float(np.sum(wt * error.real**2)) - w.size
    if exc > 0 and magnitude > MAGNITUDE_SHARE * exc:
        share = 0.0
    sin = SENSOR_OF.get(item.frf.input) if item.frf.input == "motor_angle" else None
    return PhaseSlope(item.frf.id, sin, SENSOR_OF.get(item.frf.output), tau, sigma, share)


@dataclass(frozen=True)
class ModeHit:
    """A residual mode of one FRF (one position)."""

    frf: str
    signal: str
    position: float
    frequency: float
    damping: float
    strength: float


@dataclass(frozen=True)
class Feature:
    """A misfit the model-free stage found: a missing or misplaced mode, or a dead time.

    Attributes
    ----------
    kind : {"mode", "delay"}
    frequency : float
        Median frequency over the positions [Hz] (delay: the top of the data).
    frequencies : dict
        ``{slide position [m]: frequency [Hz]}`` where it was seen.
    damping : float
        Median damping ratio of its residual modes [-].
    band : tuple of float
        ``(lo, hi)`` [Hz] that holds it at every position.
    where : dict
        ``{signal: share}`` of its strength in the motor, slide and tool signals [-].
    strength : float
        Largest residual-mode strength, in sigmas [-].
    seen, positions : int
        At how many of the data's slide positions it was seen, and how many there are.
    moves : float
        ``(max - min) / median`` of its frequency over the positions [-].
    near_model : float or None
        The model pole or zero within :data:`NEAR_MODEL` of it [Hz] (a model mode at the
        wrong frequency), or None (a mode the model lacks).
    frfs : tuple of str
        FRF ids where it was seen.
    delay : dict
        For a delay: ``{"speed": tau, "position": tau}`` [s] estimated from the slopes.
    """

    kind: str
    frequency: float
    frequencies: dict = field(default_factory=dict)
    damping: float = 0.0
    band: tuple[float, float] = (0.0, 0.0)
    where: dict = field(default_factory=dict)
    strength: float = 0.0
    seen: int = 0
    positions: int = 0
    moves: float = 0.0
    near_model: float | None = None
    frfs: tuple[str, ...] = ()
    delay: dict = field(default_factory=dict)

    @property
    def dominant(self) -> str:
        """The signal where it is strongest."""
        return max(self.where, key=self.where.get) if self.where else "motor"

    @property
    def moves_with_position(self) -> bool:
        return self.seen >= 2 and self.moves > 0.03

    def describe(self) -> str:
        """One sentence: what, where, how it behaves."""
        if self.kind == "delay":
            parts = [f"{k} encoder {v * 1e3:.2f} ms" for k, v in self.delay.items() if v]
            return (
                "phase error growing linearly with frequency (a dead time: "
                + (", ".join(parts) or "sign unclear")
                + ")"
            )
        shares = ", ".join(
            f"{s} {100 * v:.0f} %" for s, v in sorted(self.where.items(), key=lambda x: -x[1])
        )
        if self.seen >= 2:
            fs = sorted(self.frequencies.items())
            trend = (
                f"moving {fs[0][1]:.0f} -> {fs[-1][1]:.0f} Hz over the slide positions"
                if self.moves_with_position
                else "at the same frequency at every position"
            )
        else:
            trend = "at one position only"
        model = (
            f"a model mode at {self.near_model:.0f} Hz misplaced"
            if self.near_model
            else "no model mode near it"
        )
        return (
            f"resonance near {self.frequency:.0f} Hz (damping {self.damping:.3f}), seen at "
            f"{self.seen} of {self.positions} positions, {trend}; strength by signal: "
            f"{shares}; {model}"
        )

    def to_dict(self) -> dict:
        return {
            "kind": self.kind,
            "frequency_hz": self.frequency,
            "frequencies_hz": {f"{p * 1e3:g} mm": f for p, f in self.frequencies.items()},
            "damping": self.damping,
            "band_hz": list(self.band),
            "where": self.where,
            "dominant": self.dominant,
            "strength": self.strength,
            "seen": self.seen,
            "positions": self.positions,
            "moves": self.moves,
            "near_model_hz": self.near_model,
            "frfs": list(self.frfs),
            "delay_s": self.delay,
            "description": self.describe(),
        }


@dataclass(frozen=True)
class Signature:
    """The model-free analysis of one evaluation (module docstring)."""

    features: tuple[Feature, ...]
    slopes: tuple[PhaseSlope, ...]
    hits: tuple[ModeHit, ...]

    @property
    def modes(self) -> tuple[Feature, ...]:
        return tuple(f for f in self.features if f.kind == "mode")

    @property
    def delays(self) -> tuple[Feature, ...]:
        return tuple(f for f in self.features if f.kind == "delay")


def _position(item: FrfItem) -> float:
    axis, x, z = item.setting
    return x if axis == "x" else z


def _per_torque(data: Dataset, ev: Evaluation):
    """``[(item, signal, ratio H/M, sigma, frequency, still per angle)]``: slide per motor
    angle turned into slide per torque with the motor FRF measured at the same position
    (module doc)."""
    out = []
    by_setting: dict = {}
    for i, item in enumerate(data.frfs):
        by_setting.setdefault(item.setting, {})[(item.frf.input, item.frf.output)] = i
    for i, item in enumerate(data.frfs):
        e = ev.frf_error[i]
        ratio = np.exp(-e)  # H / M
        sigma = item.sigma
        f = item.frequency
        per_angle = item.frf.input == "motor_angle"
        if per_angle:
            pairs = by_setting[item.setting]
            j = pairs.get(
                ("motor_torque", "motor_speed"), pairs.get(("motor_torque", "motor_angle"))
            )
            if j is not None:
                other = data.frfs[j]
                common, ia, ib = np.intersect1d(f, other.frequency, return_indices=True)
                if common.size >= 10:
                    ratio = ratio[ia] * np.exp(-ev.frf_error[j][ib])
                    sigma = np.hypot(sigma[ia], other.sigma[ib])
                    f = common
                    per_angle = False
        out.append((item, signal_of(item.frf.output), ratio, sigma, f, per_angle))
    return out


def _thin(f, n=150) -> np.ndarray:
    """Indices of at most ``n`` points of ``f`` nearest to a log-spaced grid."""
    if f.size <= n:
        return np.arange(f.size)
    return np.unique(np.clip(np.searchsorted(f, np.geomspace(f[0], f[-1], n)), 0, f.size - 1))


def analyse(
    data: Dataset,
    ev: Evaluation,
    model_roots: dict | None = None,
    *,
    sparse: bool = True,
    workers: int | None = None,
) -> Signature:
    """The signature of ``ev`` (module docstring).

    Parameters
    ----------
    data : Dataset
    ev : Evaluation
        The model against the data.
    model_roots : dict, optional
        ``{setting: frequencies [Hz]}`` of the model's poles and zeros at each setting
        (for :attr:`Feature.near_model`).
    sparse : bool
        Run the sparse modal fit (the slow part); False: phase slopes only.
    workers : int, optional
        Worker processes for the FRFs' sparse fits (:mod:`.parallel`; the result does
        not depend on it).

    Returns
    -------
    Signature
    """
    if ev.failed or not data.frfs:
        return Signature((), (), ())
    slopes, plain = [], []
    for i, item in enumerate(data.frfs):
        if SENSOR_OF.get(item.frf.output) or item.frf.input == "motor_angle":
            slopes.append(phase_slope(item, ev.frf_error[i]))
        elif item.frf.input == "motor_torque":
            plain.append(phase_slope(item, ev.frf_error[i]))
    delay = _delay_feature(data, slopes, plain)
    hits: list[ModeHit] = []
    jobs, where = [], []
    if sparse:
        for item, signal, ratio, sigma, f, ratio_view in _per_torque(data, ev):
            e = -np.log(ratio)
            chi = np.abs(e) ** 2 / sigma**2
            exc = float(np.sum(chi)) - 2 * f.size
            if not significant(exc, f.size):
                continue
            if delay is not None:  # the dead time is not a mode: take it out first
                tau = 0.0
                if signal == "motor":
                    tau = delay.delay.get("speed", 0.0)
                elif signal == "slide":
                    tau = delay.delay.get("position", 0.0)
                    if ratio_view:  # slide per motor angle: both encoders' delays
                        tau -= delay.delay.get("speed", 0.0)
                ratio = ratio * np.exp(2j * np.pi * f * tau)
            pick = _thin(f)
            ft, rt, st = f[pick], ratio[pick], sigma[pick]
            mobility = None
            if signal == "motor" and item.frf.input == "motor_torque":
                # the collocated FRF stays passive (sparse_modes): the model's mobility
                mob = ev.frf_model[data.frfs.index(item)]
                if item.frf.output == "motor_angle":
                    mob = mob * 2j * np.pi * item.frequency
                mobility = mob[pick]
            jobs.append((ft, rt, st, mobility))
            where.append((item, signal))
    # the FRFs' sparse fits are independent: side by side in worker processes
    for (item, signal), found in zip(
        where, map_calls(_residual_modes, jobs, workers=workers), strict=True
    ):
        for m in found:
            hits.append(
                ModeHit(item.frf.id, signal, _position(item), m.frequency, m.damping, m.strength)
            )
    features = _merge(hits, data, model_roots or {})
    if delay is not None:
        features = (delay, *features)
    return Signature(tuple(features), tuple(slopes), tuple(hits))


def _residual_modes(f, ratio, sigma, mobility) -> tuple:
    """The residual modes of one FRF's ratio (:func:`slides.compare.sparse_modes.modes` of
    its sparse fit)."""
    return sm.modes(sm.sparse_fit(f, ratio, sigma, mobility=mobility), f, ratio, sigma)


def _delay_feature(data: Dataset, slopes, plain=()) -> Feature | None:
    """A dead time when the slopes are significant on the drive-sensor FRFs and the
    accelerometer FRFs (``plain``, torque in) show no such slope: a phase that lags the
    model's in every signal is the structure's, not a sensor's."""
    sig = [s for s in slopes if s.significant]
    if not sig:
        return None
    top = max(abs(s.tau) for s in sig)
    if any(
        p.share >= STRUCTURAL_SLOPE and abs(p.tau) > STRUCTURAL_SLOPE * top and p.tau * s.tau > 0
        for p in plain
        for s in sig
    ):
        return None
    # motor encoder: the motor FRFs' slope; linear encoder: the slide FRFs' slope, plus
    # the motor encoder's where the input is the motor angle (slide / angle)
    speed = [s.tau for s in slopes if s.sensor_out == "speed" and s.significant]
    t_speed = float(np.median(speed)) if speed else 0.0
    pos = []
    for s in slopes:
        if s.sensor_out == "position" and s.significant:
            pos.append(s.tau + (t_speed if s.sensor_in == "speed" else 0.0))
    t_pos = float(np.median(pos)) if pos else 0.0
    if not speed:  # only slide / angle FRFs: their slope is t_pos - t_speed
        ratio_only = [s.tau for s in slopes if s.sensor_in == "speed" and s.significant]
        if ratio_only and not pos:
            t_pos = float(np.median(ratio_only))
    f_top = max(float(i.frequency[-1]) for i in data.frfs)
    positions = len({_position(i) for i in data.frfs})
    return Feature(
        kind="delay",
        frequency=f_top,
        band=(0.0, f_top),
        where={"motor": float(len(speed)), "slide": float(len(pos))},
        strength=max(abs(s.tau) / s.sigma for s in sig),
        seen=positions,
        positions=positions,
        frfs=tuple(s.frf for s in sig),
        delay={"speed": t_speed, "position": t_pos},
    )


def _merge(hits: list[ModeHit], data: Dataset, roots: dict) -> list[Feature]:
    """Residual modes -> features: one per position within MERGE_TOLERANCE, then linked
    across positions within MOVE_RANGE, strongest first."""
    if not hits:
        return []
    positions = sorted({_position(i) for i in data.frfs})
    # per position: clusters of hits by log-frequency
    per_pos: dict[float, list[list[ModeHit]]] = {}
    for p in positions:
        hp = sorted((h for h in hits if h.position == p), key=lambda h: h.frequency)
        groups: list[list[ModeHit]] = []
        for h in hp:
            if groups and _overlap(groups[-1][-1], h):
                groups[-1].append(h)
            else:
                groups.append([h])
        per_pos[p] = groups
    # link across positions: greedy from the strongest cluster
    clusters = [
        (p, g, max(h.strength for h in g), _centre(g)) for p, gs in per_pos.items() for g in gs
    ]
    clusters.sort(key=lambda c: -c[2])
    used = set()
    features = []
    for idx, (p, g, _, fc) in enumerate(clusters):
        if idx in used:
            continue
        used.add(idx)
        members = {p: g}
        for jdx, (q, h, _, fq) in enumerate(clusters):
            if jdx in used or q in members:
                continue
            if abs(math.log(fq / fc)) <= math.log(1 + MOVE_RANGE):
                members[q] = h
                used.add(jdx)
        features.append(_feature(members, len(positions), roots, data))
    features.sort(key=lambda f: -f.strength)
    return features


#: Damping above which a residual mode's half-power band counts no wider when merging
#: (a broad fit of the collocated FRF's anti-resonance/resonance pair is one mode, a
#: fit at the largest damping is a shape, not a band).
MERGE_DAMPING = 0.15


def _overlap(a: ModeHit, b: ModeHit) -> bool:
    """Whether two residual modes (``a`` below ``b``) are one: within MERGE_TOLERANCE, or
    their half-power bands (+- zeta f) overlap."""
    if b.frequency <= a.frequency * (1 + MERGE_TOLERANCE):
        return True
    za, zb = min(a.damping, MERGE_DAMPING), min(b.damping, MERGE_DAMPING)
    return b.frequency - a.frequency <= za * a.frequency + zb * b.frequency


def _centre(g: list[ModeHit]) -> float:
    w = np.array([h.strength for h in g])
    return float(np.exp(np.sum(w * np.log([h.frequency for h in g])) / np.sum(w)))


def _feature(members: dict, n_positions: int, roots: dict, data: Dataset) -> Feature:
    freqs = {p: _centre(g) for p, g in members.items()}
    allh = [h for g in members.values() for h in g]
    where = dict.fromkeys(SIGNALS, 0.0)
    for h in allh:
        if h.signal in where:
            where[h.signal] += h.strength**2
    tot = sum(where.values()) or 1.0
    where = {k: v / tot for k, v in where.items()}
    fs = np.array(list(freqs.values()))
    med = float(np.median(fs))
    zeta = float(np.median([h.damping for h in allh]))
    half = max(3 * zeta, 0.08)
    band = (float(fs.min()) * (1 - half), float(fs.max()) * (1 + half))
    near = None
    for s, fr in roots.items():
        pos = s[1] if s[0] == "x" else s[2]
        if pos not in freqs:
            continue
        fr = np.asarray(fr, float)
        if fr.size:
            d = np.abs(np.log(fr / freqs[pos]))
            j = int(np.argmin(d))
            if d[j] <= math.log(1 + NEAR_MODEL):
                near = float(fr[j])
    return Feature(
        kind="mode",
        frequency=med,
        frequencies=dict(sorted(freqs.items())),
        damping=zeta,
        band=band,
        where=where,
        strength=max(h.strength for h in allh),
        seen=len(members),
        positions=n_positions,
        moves=float((fs.max() - fs.min()) / med) if fs.size > 1 else 0.0,
        near_model=near,
        frfs=tuple(sorted({h.frf for h in allh})),
    )


def feature_excess(feature: Feature, data: Dataset, ev: Evaluation) -> dict[str, float]:
    """The excess chi^2 of ``ev`` inside ``feature``'s band, per signal (module doc)."""
    out = dict.fromkeys(SIGNALS, 0.0)
    if ev.failed:
        return {k: math.inf for k in out}
    lo, hi = feature.band
    for i, item in enumerate(data.frfs):
        s = signal_of(item.frf.output)
        if s not in out:
            continue
        if feature.kind == "mode" and feature.frequencies:
            # the band around the feature's frequency at this item's position (it may move)
            p = _position(item)
            fp = feature.frequencies.get(p)
            if fp is None:
                fp = feature.frequency
            half = max(3 * feature.damping, 0.08)
            lo, hi = fp * (1 - half), fp * (1 + half)
        exc, _ = excess(item, ev.frf_error[i], lo, hi)
        out[s] += max(exc, 0.0)
    return out
