"""Turning stability lobes of a design's tool point (thesis eq. 1.43, Tlusty's criterion).

The compliance at the tool is the closed-loop dynamic compliance of
:mod:`slides.analyses.disturbance` (force at the tool, displacement there, with the
axis's gains and every effect that is on; without a tool model it is the slide's),
taken in the direction of one axis. In plunge or facing cuts with the chip thickness
along that axis the oriented FRF is that compliance itself; for a chip-thickness
direction at an angle, :func:`axis_lobes` takes a directional factor ``mu``
(``G_or = mu G``, 0 < mu <= 1; the cross compliances between z and x are not in the
model). :func:`slides.physics.chatter.stability_lobes` turns it into lobes.

The feed drive's own compliance is small where the controller works (below the
cut-off) and peaks around the axial mode (fig. 2.19/4.19): the lobes of a design
show at which spindle speeds and depths its slide, not its spindle or tool holder,
limits stable cutting. A real tool point adds the tool holder and the workpiece,
which a measured FRF (``slides lobes tool.frf``) can carry.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.analyses.disturbance import axis_disturbance
from slides.physics import chatter as ch
from slides.physics.cutting import OperatingPointError

#: frequency grid for the design's FRF: log-spaced, 1 Hz to just below half the speed clock
FRF_POINTS = 8000


def check_orientation(mu: float) -> float:
    """``mu`` as float if ``0 < mu <= 1``, else :class:`OperatingPointError`."""
    if not (np.isfinite(mu) and 0.0 < mu <= 1.0):
        raise OperatingPointError(f"must lie in (0, 1], got {mu:g}", field="orientation")
    return float(mu)


@dataclass(frozen=True)
class ChatterResult:
    """Stability lobes of one FRF: where it came from and the lobes.

    Attributes
    ----------
    source : str
        Design name or FRF file.
    axis : str
        ``"z"``, ``"x"`` or ``""`` for a file.
    point : str
        ``"tool"``, ``"slide"`` or ``"file"``.
    orientation : float
        Directional factor ``mu`` [-].
    lobes : Lobes
    """

    source: str
    axis: str
    point: str
    orientation: float
    lobes: ch.Lobes

    def to_dict(self, pockets: int = 5) -> dict:
        lb = self.lobes
        rpm = 30.0 / np.pi
        return {
            "source": self.source,
            "axis": self.axis,
            "point": self.point,
            "orientation": self.orientation,
            "cutting_stiffness_n_per_mm2": lb.stiffness * 1e-6,
            "min_depth_mm": lb.min_depth * 1e3,
            "min_depth_chatter_hz": lb.min_depth_hz,
            "speed_range_rpm": [float(lb.grid[0] * rpm), float(lb.grid[-1] * rpm)],
            "lobes": int(lb.lobes.size),
            "pockets": [
                {"speed_rpm": s * rpm, "depth_mm": d * 1e3} for s, d in lb.pockets(pockets)
            ],
        }


#: Most FRF points the lobes of a file are computed from: every lobe (up to 200) is
#: evaluated at every point, so memory grows with lobes x points (about 0.3 GB here; a
#: 64 MiB file of 1.7 million points took 5.4 GB).
MAX_FRF_POINTS = 50_000


def frf_lobes(
    frequency_hz, compliance, *, stiffness, speeds, orientation=1.0, source="FRF"
) -> ChatterResult:
    """Lobes of a given (measured or exported) FRF [Hz, m/N] over ``speeds`` [rad/s];
    at most :data:`MAX_FRF_POINTS` points (one ValidationError line, before any work)."""
    from slides.errors import ValidationError

    mu = check_orientation(orientation)
    f = np.asarray(frequency_hz, float)
    if f.size > MAX_FRF_POINTS:
        raise ValidationError(
            f"has {f.size:,} points, more than the {MAX_FRF_POINTS:,} the lobes are computed "
            "from (memory grows with lobes x points); give a coarser FRF",
            source=str(source),
        )
    lb = ch.stability_lobes(
        2 * np.pi * f, mu * np.asarray(compliance), stiffness=stiffness, speeds=speeds
    )
    return ChatterResult(source=source, axis="", point="file", orientation=mu, lobes=lb)


def axis_lobes(
    axis, *, stiffness, speeds, orientation=1.0, point="tool", omega=None, source=""
) -> ChatterResult:
    """Lobes of an evaluated axis's closed-loop compliance (``MachineResult.axes[name]``).

    Parameters
    ----------
    axis : AxisResult
        With a closed loop (tuned or given gains).
    stiffness : float
        Linearised cutting stiffness ``K`` [N/m^2] (:func:`slides.physics.chatter.kienzle_stiffness`).
    speeds : array_like
        Increasing spindle speeds [rad/s].
    orientation : float
        Directional factor ``mu`` in (0, 1].
    point : {"tool", "slide"}
        Where force and displacement are taken (``"tool"`` falls back to the slide
        without a tool model).
    omega : array_like, optional
        Chatter-frequency grid [rad/s]; default ``FRF_POINTS`` log-spaced points from
        1 Hz to just below half the speed clock.

    Raises
    ------
    OperatingPointError
        Bad stiffness, speeds or orientation, or no frequency with ``Re G < 0``.
    ModelError
        The axis has no closed loop.
    """
    mu = check_orientation(orientation)
    if omega is None:
        omega = 2 * np.pi * np.geomspace(1.0, 0.499 / axis.blocks.speed_period, FRF_POINTS)
    d = axis_disturbance(axis, omega=omega, point=point)
    lb = ch.stability_lobes(d.omega, mu * d.compliance, stiffness=stiffness, speeds=speeds)
    return ChatterResult(
        source=source or axis.name, axis=axis.name, point=d.point, orientation=mu, lobes=lb
    )
