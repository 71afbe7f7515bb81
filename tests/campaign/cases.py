"""Case classes and the deterministic, stratified case plan of the campaign.

A case is one measured machine (:class:`~.truth.Truth`) with a measurement plan (slide
positions, FRF kinds, frequency grid, noise) and a label: which library effect(s) a
right diagnosis names (:data:`CLASSES`). Case ``k`` of class ``c`` draws everything
from ``numpy.random.default_rng([seed, c, k])``, so a case does not depend on how many
cases are planned or which classes are selected; ``plan(n)`` cycles through the classes,
so its first 30 cases are a balanced subset of its first 200.

Stratification inside a class (``k`` the case's index in its class, ``c`` the class's
index in :data:`CLASSES`): structure ``STRUCTURES[(k + c) % 2]``, damping form
``DAMPING_FORMS[(k // 2 + c) % 4]`` (every structure x form pair in 8 consecutive
cases), sub-type ``k % 3`` (delay: position path / speed path / both; friction: motor /
slide / both; outside: encoder head / tool cover plate / motor mount) or ``k % 2``
(rocking: near 800 Hz /
200-900 Hz; fixed-fixed: far bearing softer / stiffer than the near one), axis x when
``(k + c) % 5 == 4`` (else z; the new classes fixed-fixed and rocking: x when ``k % 3
== 1``), measurement lab-style (time-domain H1, :func:`.measure.lab_h1`) for every case
of the new classes and when ``(k + c) % 3 == 1`` for the others (else the
frequency-domain H1 noise model, :func:`.measure.h1`), nut direction (``d a / d p``; -1 is the Hembrug z axis,
diagnose's default) -1 when ``k % 4`` is 0 or 3, else +1 (both directions with both
structures and within each damping-form pair), nominal values spread by ``spread`` (a
"robust" case) when ``(k + 2 c) % P == P - 1`` with ``P = round(1 / robust_share)``.

Ranges (real-machine ranges, sources in brackets):

* torsion: coupling 5-60 kN m/rad log-uniform (bellows couplings for 30-40 mm screws
  are rated 10-100 kN m/rad); effective screw G J 0.6-2.5 x geometry (the
  real screw is stiffer or softer than its nominal geometry says); coupling inertia
  split 20-80 % motor side, extra screw-side hub 0-2e-4 kg m^2, screw inertia
  0.85-1.2 x rho Ip L (the rotor takes the difference: the total stays the design's);
  torsional damping ratio 1-4 % (thesis Tables 3.4/3.5 measured 1.5-3.4 %); nut at
  5-95 % of the screw over the whole travel, either direction; 40-120 elements.
  Accepted when the first torsional mode is below 85 % of the grid's top frequency.
* nut span: ``a(p) = a0 + direction p`` with either direction; ``a0`` up to 0.5 m beyond
  the travel (z: up to 1.0 m, beyond the design's 0.72 m screw: the true screw is then
  made long enough), the chain stiffness changing by >= 4 % over the measured positions.
* tool: mass 2-15 % of the slide, 150-700 Hz on a held slide, damping 1-5 % (thesis
  §2.1.2: 305 Hz), the accelerometer on the tool mass. (``Tool.sensor_participation``
  other than 1 is not drawn: a reading ``x + r (x_tool - x)`` flattens at ``(1 - r) x``
  above the mode, 10-20 dB off any one-mass tool model at 3 kHz for r = 0.98-0.8 --
  another structure, not the library's effect with other values.)
* delay: 0.1-1 ms on the linear encoder, the motor encoder, or both.
* friction: motor side 1e4-2e5 N s/m (translational; 0.009-0.18 N m s/rad at the 6 mm
  lead), slide 5e3-1e5 N s/m, log-uniform.
* outside: encoder head 300-1500 Hz, participation 0.1-0.4; the tool accelerometer on a
  cover plate 250-1200 Hz, participation 0.1-0.4 (thesis §2.1.2: a 305 Hz cover-plate
  mode); motor mount 250-1200 Hz, housing 10-40 x the drive's rotary inertia; damping
  1.5-5 %.
* rocking (the slide pitching on its guideways, library ``rocking.pitch.v1``): pitch
  frequency 700-900 Hz (half the cases: the issue's rigid-body mode near 800 Hz) or
  200-900 Hz, gyration radius 0.15-0.3 m, nut / scale / tool offsets from the centre of
  mass 3-10 / 5-20 / 10-35 cm of either sign, damping 1.5-5 %; always measured at the
  linear scale and at the tool.
* fixed-fixed (a second thrust bearing at the far end; the design file says
  fixed-supported; library: ``axial_stiffness.nut_position.v1`` with ``settings.supports
  = "fixed-fixed"``): far bearing + side plate 0.3-1 or 1-3 x the near one
  (log-uniform), the bearings the design's screw length apart, the nut at 5-95 % of it
  over the whole travel in either direction; the chain stiffness changing by >= 4 %
  over the measured positions (the axial mode moves >= 2 %).

Every hidden effect must be measurable: somewhere in the planned FRFs it changes the
response by at least 10 % (log magnitude or phase); a draw that is not is redrawn.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from . import truth as tr
from .design import AXES, AxisDesign

#: class label -> the library effects a right diagnosis accepts (in any order)
CLASSES: dict[str, tuple[str, ...]] = {
    "none": (),
    "delay": ("sensors.delay.v1",),
    "torsion": ("torsion.coupled_screw.v1",),
    "nut_span": ("axial_stiffness.nut_position.v1",),
    "tool": ("tool_structure.tool_mode.v1",),
    "friction": ("friction.viscous.v1",),
    "outside": (),
    "torsion+nut_span": ("torsion.coupled_screw.v1", "axial_stiffness.nut_position.v1"),
    "delay+tool": ("sensors.delay.v1", "tool_structure.tool_mode.v1"),
    "fixed_fixed": ("axial_stiffness.nut_position.v1",),
    "rocking": ("rocking.pitch.v1",),
}

#: classes added with the fixed-fixed screw and the rocking slide (their own axis and
#: measurement stratification, module docstring); the index of a class in CLASSES seeds
#: its cases, so new classes are appended
NEW_CLASSES = ("fixed_fixed", "rocking")

#: label -> the candidate ``settings`` a right diagnosis reports (when it reports any)
SETTINGS: dict[str, dict[str, str]] = {"fixed_fixed": {"supports": "fixed-fixed"}}

#: how a case's FRFs are estimated (:mod:`.measure`): the frequency-domain H1 noise model,
#: or a lab-style time-domain H1 (periodic random excitation, Welch, coherence)
MEASUREMENTS = ("h1", "lab")

#: FRF sets a test lab might take (kinds of :data:`truth.KINDS`); a class adds what it needs
TEMPLATES = (
    ("speed", "slide_angle", "tool"),
    ("speed", "slide_angle", "tool"),
    ("speed", "slide_torque"),
    ("speed", "slide_angle"),
    ("speed", "slide_torque", "tool"),
    ("slide_angle", "tool"),
    ("speed", "tool"),
    ("speed", "slide_angle", "slide_torque", "tool"),
)

DELAY_PATHS = ("position", "speed", "both")
FRICTION_SIDES = ("motor", "slide", "both")
#: sub-types of the outside class (physics no library effect has)
OUTSIDE_SUBTYPES = tr.OUTSIDE_KINDS
#: the rocking class: a pitch mode near 800 Hz (700-900 Hz, the issue's case), or 200-900 Hz
ROCKING_BANDS = ("near_800", "wide")
#: the fixed-fixed class: far bearing 0.3-1 x or 1-3 x the near one (log-uniform)
FAR_BEARINGS = ("softer", "stiffer")


@dataclass(frozen=True)
class Case:
    """One planned measurement of one truth.

    ``grid`` is ``{"spacing": "log" | "linear", "points", "fmin", "fmax"}`` [Hz], or
    for a lab-style case ``{"spacing": "lines", "lines", "fmin", "fmax"}`` (an
    analyser's ``lines`` lines of ``fmax / lines`` up to ``fmax``, those from ``fmin``
    written); ``noise`` ``{"sigma", "floor", "averages"}`` (:func:`.measure.h1`), for
    a lab-style case ``{"input", "floor", "encoder_floor", "averages"}`` (per record,
    :func:`.measure.lab_h1`); ``measurement`` one of :data:`MEASUREMENTS`.
    """

    id: str
    label: str
    index: int
    seed: int
    truth: tr.Truth
    positions: tuple[float, ...]
    kinds: tuple[str, ...]
    grid: dict
    noise: dict
    robust: bool = False
    nominal_spread: float = 0.0
    subtype: str = ""
    expected: tuple[str, ...] = field(default=())
    measurement: str = "h1"
    speed: bool = False

    @property
    def axis(self) -> str:
        return self.truth.design.name

    @property
    def settings(self) -> dict[str, str]:
        """The candidate settings a right diagnosis reports (:data:`SETTINGS`)."""
        return dict(SETTINGS.get(self.label, {}))

    @property
    def frequency(self) -> np.ndarray:
        g = self.grid
        if g["spacing"] == "lines":
            df = g["fmax"] / g["lines"]
            k0 = max(1, math.ceil(g["fmin"] / df - 1e-9))
            return np.arange(k0, g["lines"] + 1) * df
        if g["spacing"] == "log":
            return np.geomspace(g["fmin"], g["fmax"], g["points"])
        return np.linspace(g["fmin"], g["fmax"], g["points"])

    @property
    def mid_position(self) -> float:
        return float(self.positions[len(self.positions) // 2])

    def outside_frequency(self) -> float | None:
        return self.truth.outside_frequency(self.mid_position)

    def rocking_frequency(self) -> float | None:
        return self.truth.rocking_frequency(self.mid_position)

    @property
    def frf_count(self) -> int:
        return len(self.positions) * len(self.kinds)


def plan(
    n: int,
    seed: int = 0,
    *,
    classes=None,
    robust_share: float = 0.2,
    spread: float = 0.03,
    nominal_spread: float = 0.0,
) -> list[Case]:
    """``n`` cases cycling through ``classes`` (default all of :data:`CLASSES`).

    Parameters
    ----------
    n : int
        Number of cases.
    seed : int
        Campaign seed.
    classes : sequence of str, optional
        Class labels to draw from (each keeps its own stream of cases).
    robust_share : float
        Share of cases whose nominal values are spread by ``spread`` (0: none).
    spread : float
        Relative spread of a robust case's nominal values [-].
    nominal_spread : float
        Relative spread of every other case's nominal values [-] (default 0: the design).
    """
    names = list(CLASSES) if classes is None else list(classes)
    unknown = [c for c in names if c not in CLASSES]
    if unknown:
        raise ValueError(f"unknown class {unknown[0]!r}; expected one of {list(CLASSES)}")
    return [
        make_case(
            names[i % len(names)],
            i // len(names),
            seed,
            robust_share=robust_share,
            spread=spread,
            nominal_spread=nominal_spread,
        )
        for i in range(n)
    ]


#: the speed benchmark (tests/benchmarks/diagnose_campaign.py --speed): generator
#: :func:`speed_plan`, seed 0, 12 sets of 12 FRFs
SPEED_SEED = 0
SPEED_SETS = 12


def speed_plan(n: int = SPEED_SETS, seed: int = SPEED_SEED, *, classes=None) -> list[Case]:
    """``n`` sets of 12 FRFs (3 positions x the 4 kinds) cycling through ``classes``
    (default all of :data:`CLASSES`), at the design's nominal values
    (:func:`make_case` with ``speed=True``, ``robust_share=0``)."""
    names = list(CLASSES) if classes is None else list(classes)
    unknown = [c for c in names if c not in CLASSES]
    if unknown:
        raise ValueError(f"unknown class {unknown[0]!r}; expected one of {list(CLASSES)}")
    return [
        make_case(names[i % len(names)], i // len(names), seed, robust_share=0.0, speed=True)
        for i in range(n)
    ]


def make_case(
    label: str,
    k: int,
    seed: int = 0,
    *,
    robust_share: float = 0.2,
    spread: float = 0.03,
    nominal_spread: float = 0.0,
    speed: bool = False,
) -> Case:
    """Case ``k`` of class ``label`` (module docstring).

    ``speed``: a set of the speed benchmark (:func:`speed_plan`): 3 positions x the 4
    FRF kinds = 12 FRFs, drawn from its own stream ``[seed, c, k, 9]``, id
    ``speed-<label>-<k>``.
    """
    c = list(CLASSES).index(label)
    rng = np.random.default_rng([seed, c, k, 9] if speed else [seed, c, k])
    structure = tr.STRUCTURES[(k + c) % 2]
    damping = tr.DAMPING_FORMS[(k // 2 + c) % 4]
    new = label in NEW_CLASSES
    axis = "x" if ((k % 3 == 1) if new else ((k + c) % 5 == 4)) else "z"
    measurement = "lab" if new or (k + c) % 3 == 1 else "h1"
    sub = k % 3
    period = max(1, round(1 / robust_share)) if robust_share > 0 else 0
    robust = bool(period) and (k + 2 * c) % period == period - 1
    level = spread if robust else nominal_spread
    d = AXES[axis].spread(rng, level)
    parts = set(label.split("+"))
    grid = _grid(rng, friction="friction" in parts)
    positions = _positions(rng, d, n=3 if speed else None)
    noise = {
        "sigma": float(rng.uniform(0.01, 0.05)),
        "floor": float(rng.uniform(0.01, 0.06)),
        "averages": int(rng.integers(20, 101)),
    }
    if measurement == "lab":  # its own stream: the other draws stay as they were
        lab = np.random.default_rng([seed, c, k, 2])
        lines = 1600 if "friction" in parts else 800
        grid = {"spacing": "lines", "lines": lines, "fmin": grid["fmin"], "fmax": grid["fmax"]}
        noise = {  # per record (block): the average of n_d blocks is sqrt(n_d) cleaner
            "input": float(lab.uniform(0.02, 0.1)),
            "floor": float(lab.uniform(0.05, 0.2)),
            "encoder_floor": float(lab.uniform(0.01, 0.05)),
            "averages": noise["averages"],
        }
    subtype = ""
    if "delay" in parts:
        subtype = DELAY_PATHS[sub]
    elif "friction" in parts:
        subtype = FRICTION_SIDES[sub]
    elif "outside" in parts:
        subtype = OUTSIDE_SUBTYPES[k % len(OUTSIDE_SUBTYPES)]
    elif "rocking" in parts:
        subtype = ROCKING_BANDS[k % 2]
    elif "fixed_fixed" in parts:
        subtype = FAR_BEARINGS[k % 2]
    kinds = tuple(tr.KINDS) if speed else _kinds(rng, parts, subtype)
    base = tr.Truth(
        d,
        structure=structure,
        damping=damping,
        axial_elements=int(rng.integers(40, 121)),
        screw_mass_share=float(rng.uniform(0.2, 0.45)),
    )
    case = Case(
        id=f"speed-{label}-{k:03d}" if speed else f"{label}-{k:03d}",
        label=label,
        index=k,
        seed=seed,
        truth=base,
        positions=positions,
        kinds=kinds,
        grid=grid,
        noise=noise,
        robust=robust,
        nominal_spread=level,
        subtype=subtype,
        expected=CLASSES[label],
        measurement=measurement,
        speed=speed,
    )
    for _ in range(200):
        t = _hidden(rng, base, parts, subtype, case)
        if t is not None and _measurable(case, t, parts):
            return replace(case, truth=t)
    raise RuntimeError(f"no measurable draw for {case.id}")  # pragma: no cover


# --------------------------------------------------------------------------- measurement plan
def _grid(rng, *, friction: bool) -> dict:
    log = rng.uniform() < 0.6
    return {
        "spacing": "log" if log else "linear",
        "points": int(rng.integers(150, 501) if log else rng.integers(400, 801)),
        "fmin": round(float(rng.uniform(5.0, 8.0 if friction else 20.0)), 2),
        "fmax": round(float(rng.uniform(2000.0, 4000.0)), 0),
    }


def _positions(rng, d: AxisDesign, n: int | None = None) -> tuple[float, ...]:
    lo, hi = d.travel
    span = hi - lo
    grid = np.arange(lo + 0.04 * span, hi - 0.04 * span + 1e-9, 0.001)
    n = int(rng.integers(2, 5)) if n is None else n
    for _ in range(1000):
        p = np.sort(rng.choice(grid, n, replace=False))
        if np.diff(p).min() >= 0.12 * span and p[-1] - p[0] >= 0.4 * span:
            return tuple(round(float(v), 3) for v in p)
    raise RuntimeError("no position set")  # pragma: no cover


def _kinds(rng, parts: set, subtype: str) -> tuple[str, ...]:
    kinds = set(TEMPLATES[int(rng.integers(len(TEMPLATES)))])
    need: list[tuple[str, ...]] = []  # each: at least one of these
    if "tool" in parts:
        need.append(("tool",))
    if "delay" in parts:
        if subtype in ("position", "both"):
            need.append(("slide_angle", "slide_torque"))
        if subtype in ("speed", "both"):
            need.append(("speed", "slide_angle"))
    if "friction" in parts:
        need.append(("speed",))
    if subtype == "encoder_head":
        need.append(("slide_angle", "slide_torque"))
    elif subtype == "cover_plate":
        need.append(("tool",))
    elif "rocking" in parts:  # seen at the linear scale and at the tool
        need.append(("slide_angle", "slide_torque"))
        need.append(("tool",))
    elif subtype == "motor_mount":
        need.append(("speed", "slide_angle"))
    for options in need:
        if not kinds & set(options):
            kinds.add(options[int(rng.integers(len(options)))])
    return tuple(k for k in tr.KINDS if k in kinds)


# --------------------------------------------------------------------------- hidden physics
def _hidden(rng, base: tr.Truth, parts: set, subtype: str, case: Case) -> tr.Truth | None:
    """One draw of the hidden physics of ``parts`` on ``base`` (None: draw again)."""
    d = base.design
    lo, hi = d.travel
    t = base
    fmax = case.grid["fmax"]
    fmin = case.grid["fmin"]
    if "nut_span" in parts:
        direction = _direction(case.index)
        if direction < 0:
            a0 = float(rng.uniform(hi + 0.05, hi + 0.5))
        else:
            a0 = float(rng.uniform(0.05, 0.45))
        a = [a0 + direction * p for p in (lo, hi)]
        ks = [d.chain(a0 + direction * p) for p in case.positions]
        if max(ks) / min(ks) < 1.04:
            return None
        t = replace(
            t, nut_span=tr.NutSpan(a0, direction), screw_length=max(d.length, max(a) + 0.03)
        )
    if "torsion" in parts:
        length = t.length
        if t.nut_span is not None:
            a0, direction = t.nut_span.span_at_zero, t.nut_span.direction
        else:
            direction = _direction(case.index)
            if direction < 0:
                a0 = float(rng.uniform(hi + 0.05 * length, 0.95 * length))
            else:
                a0 = float(rng.uniform(0.05 * length, 0.95 * length - hi))
        tor = tr.Torsion(
            coupling_stiffness=float(math.exp(rng.uniform(math.log(5e3), math.log(6e4)))),
            gj_factor=float(rng.uniform(0.6, 2.5)),
            coupling_split=float(rng.uniform(0.2, 0.8)),
            hub_inertia=float(rng.uniform(0.0, 2e-4)),
            screw_inertia_factor=float(rng.uniform(0.85, 1.2)),
            damping_ratio=float(rng.uniform(0.01, 0.04)),
            nut_at_zero=a0,
            direction=direction,
            elements=int(rng.integers(40, 121)),
        )
        j_hub = (1 - tor.coupling_split) * d.coupling_inertia + tor.hub_inertia
        j_screw = tor.screw_inertia_factor * d.density * d.polar_moment * length
        if d.total_inertia - j_hub - j_screw < 0.3 * d.rotor_inertia:
            return None
        t = replace(t, torsion=tor)
        ft = t.torsional_frequency(case.mid_position)
        if not 2.5 * d.axial_frequency() < ft < 0.85 * fmax:
            return None
    if "tool" in parts:
        t = replace(
            t,
            tool=tr.Tool(
                mass_fraction=float(rng.uniform(0.02, 0.15)),
                frequency=float(rng.uniform(150.0, 700.0)),
                damping_ratio=float(rng.uniform(0.01, 0.05)),
            ),
        )
    if "delay" in parts:
        pos = float(rng.uniform(1e-4, 1e-3)) if subtype in ("position", "both") else 0.0
        spd = float(rng.uniform(1e-4, 1e-3)) if subtype in ("speed", "both") else 0.0
        t = replace(t, delay=tr.Delay(position=pos, speed=spd))
    if "friction" in parts:
        motor = math.exp(rng.uniform(math.log(1e4), math.log(2e5)))
        slide = math.exp(rng.uniform(math.log(5e3), math.log(1e5)))
        t = replace(
            t,
            friction=tr.Friction(
                motor=motor if subtype in ("motor", "both") else 0.0,
                slide=slide if subtype in ("slide", "both") else 0.0,
                motor_at=str(rng.choice(("rotor", "screw"))),
            ),
        )
    if "fixed_fixed" in parts:
        direction = _direction(case.index)
        length = d.length  # bearing to bearing: the design's screw
        if direction < 0:
            a0 = float(rng.uniform(hi + 0.05 * length, 0.95 * length))
        else:
            a0 = float(rng.uniform(0.05 * length, 0.95 * length - hi))
        lo_r, hi_r = (0.3, 1.0) if subtype == "softer" else (1.0, 3.0)
        ratio = math.exp(rng.uniform(math.log(lo_r), math.log(hi_r)))
        ff = tr.FixedFixed(ratio * d.bearing_support, a0, direction)
        t = replace(t, fixed_fixed=ff)
        ks = [t.chain_stiffness(p) for p in case.positions]
        if max(ks) / min(ks) < 1.04:  # the mode moves >= 2 % over the measured positions
            return None
    if "rocking" in parts:
        sign = lambda: float(rng.choice((-1.0, 1.0)))  # noqa: E731
        lo_f = 700.0 if subtype == "near_800" else 200.0
        r = tr.Rocking(
            float(rng.uniform(lo_f, 900.0)),
            float(rng.uniform(0.015, 0.05)),
            gyration_radius=float(rng.uniform(0.15, 0.3)),
            nut_offset=sign() * float(rng.uniform(0.03, 0.1)),
            encoder_offset=sign() * float(rng.uniform(0.05, 0.2)),
            tool_offset=sign() * float(rng.uniform(0.1, 0.35)),
        )
        t = replace(t, rocking=r)
        fr = t.rocking_frequency(case.mid_position)
        if not 1.5 * fmin < fr < 0.8 * fmax:
            return None
    if "outside" in parts:
        zeta = float(rng.uniform(0.015, 0.05))
        if subtype == "encoder_head":
            o = tr.Outside(
                "encoder_head",
                float(rng.uniform(300.0, 1500.0)),
                zeta,
                participation=float(rng.uniform(0.1, 0.4)),
            )
        elif subtype == "cover_plate":
            o = tr.Outside(
                "cover_plate",
                float(rng.uniform(250.0, 1200.0)),
                zeta,
                participation=float(rng.uniform(0.1, 0.4)),
            )
        else:
            o = tr.Outside(
                "motor_mount",
                float(rng.uniform(250.0, 1200.0)),
                zeta,
                inertia_ratio=float(rng.uniform(10.0, 40.0)),
            )
        t = replace(t, outside=o)
        fo = t.outside_frequency(case.mid_position)
        if not 1.5 * fmin < fo < 0.8 * fmax:
            return None
    return t


def _direction(k: int) -> int:
    """The nut's direction of travel for case ``k``: -1, +1, +1, -1, ... (module docstring)."""
    return -1 if k % 4 in (0, 3) else 1


#: which Truth field each class part switches on
PART_FIELDS = {
    "delay": ("delay",),
    "torsion": ("torsion",),
    "nut_span": ("nut_span", "screw_length"),
    "tool": ("tool",),
    "friction": ("friction",),
    "outside": ("outside",),
    "fixed_fixed": ("fixed_fixed",),
    "rocking": ("rocking",),
}


def _measurable(case: Case, t: tr.Truth, parts: set) -> bool:
    """Every hidden part changes some planned FRF by >= 10 % (log magnitude or phase)."""
    g = case.grid
    f = np.geomspace(g["fmin"], g["fmax"], 200)  # 1.5-3 % steps: resolves every mode here
    for part in parts - {"none"}:
        off = replace(t, **{n: None for n in PART_FIELDS[part]})
        dev = 0.0
        for p in case.positions:
            a, b = t.frfs(p, f), off.frfs(p, f)
            for kind in case.kinds:
                dev = max(dev, float(np.abs(np.log(a[kind] / b[kind])).max()))
        if dev < 0.1:
            return False
    return True
