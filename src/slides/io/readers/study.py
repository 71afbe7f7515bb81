"""Read a study file (``kind: study``): the study and its base design, checked."""

from __future__ import annotations

from pathlib import Path

from slides.errors import StudyError
from slides.io.readers.designs import resolve_extends, without_tolerances
from slides.io.readers.yaml_files import check_kind, read_yaml
from slides.sweep.study import Study, check_study, study_from_data


def load_study(path: str | Path, data: dict | None = None) -> tuple[Study, dict]:
    """Validate a study file; returns (study, resolved base design data).

    ``data``: the file's mapping if already read. The base is a design file relative to
    the study file, or inline; its ``extends`` is resolved, then the study is checked
    (:func:`slides.sweep.study.check_study`).
    """
    p = Path(path)
    data = read_yaml(p) if data is None else data
    check_kind(data, "study", source=str(p))  # a design or manifest given here
    study = study_from_data(data, source=str(p))
    if isinstance(study.base, str):
        bp = p.parent / study.base
        if not bp.exists():
            raise StudyError(f"base design {study.base!r} not found", source=str(p), field="base")
        base = without_tolerances(resolve_extends(bp, read_yaml(bp)))
    else:
        base = without_tolerances(resolve_extends(p, dict(study.base)))
    check_study(study, base, source=str(p))
    return study, base
