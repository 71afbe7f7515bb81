"""Tool versus slide: does the linear encoder still represent the tool below the cut-off?

The position loop closes on the slide's linear encoder; the tool sits on the slide (on
the z axis, with the whole x axis in between). Thesis §3.3.1 measured the amplitude
ratio tool / slide under motor excitation: about 1.0 at low frequency, climbing to
about 1.4 at the axial resonance, with 40-50 Hz an acceptable bound for the x axis
and less than 5 % at 100 Hz. Within the closed-loop bandwidth the loop makes the
*slide* follow the setpoint; where the ratio departs from 1 there, the tool does not.

With a tool model on the plant (``tool_structure.tool_mode.v1``: the drive spec's tool
mode, :attr:`slides.plant.spec.DriveSpec.has_tool`), the amplification is
``A(s) = tool_position / slide_position`` per motor torque, tool per slide displacement
when the motor drives the axis. Without one, ``A = 1`` (the model has no structure between slide and
tool) and the check says so.

Warning: when ``max | |A(j w)| - 1 |`` over ``0 < f <= cut-off`` exceeds the tolerance
(default 10 %, about 1 dB: 1 dB is +12 % / -11 %), the cut-off lies where the encoder
no longer represents the tool.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slides.pipeline import AxisResult
from slides.plant.structural import Plant

#: allowed | |A| - 1 | below the cut-off [-]
TOLERANCE = 0.10


def tool_amplification(plant: Plant, omega) -> np.ndarray:
    """Tool / slide displacement under motor drive on ``omega`` [rad/s] [-] (1 without a tool model).

    Parameters
    ----------
    plant : Plant
        The axis's plant (``AxisResult.plant``).
    omega : array_like
        Frequencies [rad/s], positive.
    """
    omega = np.asarray(omega, float)
    if not plant.has_tool:
        return np.ones(omega.shape, complex)
    r = plant.response(1j * omega)
    return r["tool_position"] / r["slide_position"]


@dataclass(frozen=True)
class ToolCheck:
    """Amplification slide -> tool of one axis and the verdict below its cut-off.

    Attributes
    ----------
    axis : str
    has_model : bool
        The plant models the tool (else the amplification is 1 by construction).
    omega : ndarray
        Frequencies [rad/s].
    amplification : ndarray
        ``A(j omega)`` [-], complex.
    cutoff_hz : float or None
        Closed position loop cut-off [Hz].
    max_deviation : float
        ``max | |A| - 1 |`` for ``f <= cutoff`` [-] (0 without a cut-off).
    max_deviation_db : float
        The same as ``max | 20 log10 |A| |`` [dB].
    tolerance : float
        The limit used [-].
    """

    axis: str
    has_model: bool
    omega: np.ndarray
    amplification: np.ndarray
    cutoff_hz: float | None
    max_deviation: float
    max_deviation_db: float
    tolerance: float

    @property
    def warning(self) -> str | None:
        """One line when the tool departs from the slide below the cut-off, else None."""
        if not self.has_model or self.max_deviation <= self.tolerance:
            return None
        return (
            f"{self.axis}: the tool moves up to {self.max_deviation:.0%} "
            f"({self.max_deviation_db:.1f} dB) more or less than the slide below the "
            f"cut-off {self.cutoff_hz:.1f} Hz: the linear encoder does not represent the tool there"
        )

    @property
    def note(self) -> str:
        if not self.has_model:
            return f"{self.axis}: no tool model on the plant: tool = slide (amplification 1)"
        if self.cutoff_hz is None:
            return f"{self.axis}: no cut-off (no stable closed loop): nothing to check"
        return self.warning or (
            f"{self.axis}: tool within {self.max_deviation:.1%} of the slide below the cut-off"
        )

    def to_dict(self) -> dict:
        return {
            "axis": self.axis,
            "has_tool_model": self.has_model,
            "cutoff_hz": self.cutoff_hz,
            "max_deviation": self.max_deviation,
            "max_deviation_db": self.max_deviation_db,
            "tolerance": self.tolerance,
            "warning": self.warning,
            "note": self.note,
        }


def check_tool(axis: AxisResult, *, omega=None, tolerance: float = TOLERANCE) -> ToolCheck:
    """Amplification slide -> tool of an evaluated axis and the cut-off verdict.

    Parameters
    ----------
    axis : AxisResult
        ``MachineResult.axes[name]``.
    omega : array_like, optional
        Frequencies [rad/s]; default 1 Hz to half the speed clock, 800 points.
    tolerance : float
        Allowed ``| |A| - 1 |`` below the cut-off [-].
    """
    if omega is None:
        omega = 2 * np.pi * np.geomspace(1.0, 0.499 / axis.blocks.speed_period, 800)
    omega = np.asarray(omega, float)
    amp = tool_amplification(axis.plant, omega)
    fc = axis.cutoff_hz
    below = omega <= 2 * np.pi * fc if fc else np.zeros(omega.shape, bool)
    mag = np.abs(amp[below])
    dev = float(np.max(np.abs(mag - 1.0))) if mag.size else 0.0
    dev_db = float(np.max(np.abs(20 * np.log10(mag)))) if mag.size else 0.0
    return ToolCheck(
        axis=axis.name,
        has_model=axis.plant.has_tool,
        omega=omega,
        amplification=amp,
        cutoff_hz=fc,
        max_deviation=dev,
        max_deviation_db=dev_db,
        tolerance=float(tolerance),
    )
