"""Helpers every command shares: progress lines on stderr, the infeasible-design exit."""

from __future__ import annotations

from collections.abc import Callable

import typer

from slides.errors import InfeasibleDesignError


def progress_printer(enabled: bool, *, prefix: str = "") -> Callable[[str], None] | None:
    """A ``progress(line)`` callback that prints to stderr, or None with ``--no-progress``.

    The library functions take such a callback and never print themselves, so stdout
    stays the result alone (pure JSON with ``--json``).
    """
    if not enabled:
        return None

    def say(line: str) -> None:
        typer.echo(f"{prefix}{line}", err=True)

    return say


PROGRESS_HELP = "Progress lines on stderr (--no-progress: quiet)."


def infeasible(source, problems: list[str]) -> InfeasibleDesignError:
    """The exit-3 error printed after the full report (``run``, ``track``).

    ``error[E220]: DESIGN: evaluated, not feasible: z: mass_ratio violated: ...``.
    """
    more = f"; and {len(problems) - 3} more" if len(problems) > 3 else ""
    return InfeasibleDesignError(
        f"evaluated, not feasible: {'; '.join(problems[:3])}{more}", source=str(source)
    )
