"""Exception classes with stable codes.

Every error a user can cause is a :class:`SlidesError` with a short, stable
``code`` and a one-line message. The CLI prints ``error[CODE]: message`` and
exits non-zero; the traceback is shown only with ``--verbose``.

Exit codes: 0 success; 1 a ``--check`` found committed results out of date; 2 bad
input (file, field, value, output path; nothing written or changed); 3 the design was
evaluated but is infeasible or has no stable tuning (``run``, ``track``); 130
interrupted.
"""

from __future__ import annotations

#: Longest message an error prints (a value that echoes a huge input is cut here).
MAX_MESSAGE = 400


def shorten(text: str, limit: int = MAX_MESSAGE) -> str:
    """``text`` on one line, cut to ``limit`` characters with an ellipsis.

    >>> shorten("a" * 10, 5)
    'aaaa…'
    """
    text = " ".join(str(text).split())
    return text if len(text) <= limit else text[: limit - 1] + "…"


class SlidesError(Exception):
    """Base class: ``code`` is stable across releases, ``exit_code`` is the CLI's.

    The message is kept on one line and at most :data:`MAX_MESSAGE` characters, and so
    are the source and field it names.
    """

    code = "E000"
    exit_code = 2

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
        message = shorten(message)
        source = None if source is None else shorten(source, 200)
        field = None if field is None else shorten(field, 200)
        self.message = message
        self.source = source
        self.field = field
        super().__init__(self.line())

    def line(self) -> str:
        where = ""
        if self.source:
            where += f"{self.source}: "
        if self.field:
            where += f"{self.field}: "
        return f"{where}{self.message}"


class InputFileError(SlidesError):
    """A file is missing, unreadable or not valid YAML."""

    code = "E100"


class MeasurementDataError(InputFileError):
    """A measurement data file (CSV, UFF, trace) has bad content; names the file and row."""

    code = "E104"


class OutputFileError(SlidesError):
    """An output path cannot be written (missing folder, read-only, an input, wrong format)."""

    code = "E130"


class ValidationError(SlidesError):
    """A design or study violates the schema (field, unit, range)."""

    code = "E101"


class UnitError(ValidationError):
    """A quantity has the wrong dimension or cannot be parsed."""

    code = "E102"


class EffectError(ValidationError):
    """An unknown effect name, or parameters that do not fit it."""

    code = "E103"


class StudyError(SlidesError):
    """A study file is inconsistent (unknown field, empty sweep, missing base)."""

    code = "E110"


class StoreError(SlidesError):
    """A case store is corrupt, foreign or from an incompatible study."""

    code = "E120"


class ModelError(SlidesError):
    """The model cannot be evaluated for this design (e.g. non-physical result)."""

    code = "E200"


class TuningError(SlidesError):
    """No controller gains satisfy the robustness limits ("no stable tuning")."""

    code = "E210"


class InfeasibleDesignError(SlidesError):
    """The design was evaluated, but it is infeasible or has no stable tuning.

    Not a user error: the command prints its full report and then exits with 3, so a
    script can tell "bad input" (2) from "evaluated, does not work" (3).
    """

    code = "E220"
    exit_code = 3


class CheckError(SlidesError):
    """Committed results differ from what the code computes."""

    code = "E300"
    exit_code = 1
