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


OVERWRITE_HELP = "Replace an output file that exists (otherwise it is refused)."


def overwrite_option(*aliases: str):
    """The one ``--overwrite`` flag every command that writes a user-named file has."""
    return typer.Option(False, "--overwrite", *aliases, help=OVERWRITE_HELP)


def robust_option():
    """The ``--robust`` flag of ``run`` and ``explain``: the guaranteed cut-off too."""
    return typer.Option(
        False,
        "--robust",
        help="Also the guaranteed cut-off over the design's tolerances (its tolerances: "
        "section, else the documented defaults): retuned, and with the nominal gains.",
    )


def given(ctx: typer.Context, name: str) -> bool:
    """True when the option ``name`` (its parameter name) was given on the command line
    (or by an environment variable), not left at its default."""
    src = ctx.get_parameter_source(name)  # by name: typer may vendor its own click
    return src is not None and src.name not in ("DEFAULT", "DEFAULT_MAP")


def only_with(ctx: typer.Context, names: dict[str, str], *, acts: bool, needs: str) -> None:
    """Refuse options that would be accepted and then ignored: each of ``names``
    (parameter name -> option spelling) given while ``acts`` is False is one line, exit 2
    ("--mc acts only with --kc11")."""
    from slides.errors import ValidationError

    if acts:
        return
    for name, spelled in names.items():
        if given(ctx, name):
            raise ValidationError(f"acts only {needs}; drop it or add what it needs", field=spelled)
