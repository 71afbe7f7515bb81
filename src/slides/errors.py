"""Exception classes with stable codes.

Every error a user can cause is a :class:`SlidesError` with a short, stable
``code`` and a one-line message. The CLI prints ``error[CODE]: message`` and
exits non-zero; the traceback is shown only with ``--verbose``.
"""

from __future__ import annotations


class SlidesError(Exception):
    """Base class: ``code`` is stable across releases, ``exit_code`` is the CLI's."""

    code = "E000"
    exit_code = 2

    def __init__(self, message: str, *, source: str | None = None, field: str | None = None):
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


class CheckError(SlidesError):
    """Committed results differ from what the code computes."""

    code = "E300"
    exit_code = 1
