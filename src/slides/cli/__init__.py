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
    if not verbose:
        # extreme but valid designs drive the loop arithmetic through inf/nan, which the
        # stages turn into a one-line result or error; numpy's warnings about it would
        # break the one-line promise (shown with --verbose)
        import warnings

        warnings.filterwarnings("ignore", category=RuntimeWarning)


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
        explain,
        export_frf,
        lobes,
        report,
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
    """The ``slides`` entry point: exit codes 0, 1, 2, 3 as the errors say; 130 when
    interrupted (Ctrl-C) in any command, not click's "Aborted!" with 1."""
    try:
        code = app(args=argv, standalone_mode=False)
    except SlidesError as exc:  # raised outside a command's own handler
        typer.echo(f"error[{exc.code}]: {exc.line()}", err=True)
        sys.exit(exc.exit_code)
    except KeyboardInterrupt:
        typer.echo("interrupted", err=True)
        sys.exit(130)
    except Exception as exc:
        # click's exceptions (typer may vendor click, so matched by behaviour): Abort is
        # how click reports Ctrl-C; a usage error shows its message and exits 2
        if type(exc).__name__ == "Abort":
            typer.echo("interrupted", err=True)
            sys.exit(130)
        if hasattr(exc, "show") and isinstance(getattr(exc, "exit_code", None), int):
            exc.show()
            sys.exit(exc.exit_code)
        raise
    sys.exit(code if isinstance(code, int) else 0)
