"""The Typer app: one module per command, each a thin layer over a library function."""

from __future__ import annotations

import sys
import traceback

import typer

from slides.errors import SlidesError

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    help="slides: design-cycle tool for CNC cross-slides (two stacked ball-screw drives).",
    pretty_exceptions_enable=False,
)

STATE = {"verbose": False}


@app.callback()
def _root(
    verbose: bool = typer.Option(False, "--verbose", "-v", help="Show tracebacks on errors."),
):
    STATE["verbose"] = verbose


def fail(exc: SlidesError) -> None:
    """Print the one-line error and exit with its code (traceback only with --verbose)."""
    if STATE["verbose"]:
        traceback.print_exception(exc)
    typer.echo(f"error[{exc.code}]: {exc.line()}", err=True)
    raise typer.Exit(exc.exit_code)


def _register():
    from slides.cli import (  # noqa: F401
        calibrate,
        compare,
        diagnose,
        disturbance,
        export_frf,
        lobes,
        run,
        schema,
        search,
        spindle,
        sweep,
        table,
        track,
    )


_register()


def main(argv: list[str] | None = None) -> None:
    try:
        app(args=argv, standalone_mode=True)
    except SlidesError as exc:  # raised outside a command's own handler
        typer.echo(f"error[{exc.code}]: {exc.line()}", err=True)
        sys.exit(exc.exit_code)
