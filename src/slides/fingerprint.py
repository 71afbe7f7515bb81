"""A fingerprint of the model code, so a case store never mixes model versions."""

from __future__ import annotations

import functools
import hashlib
from pathlib import Path

#: the parts of the package whose code decides a case's result
MODEL_PARTS = (
    "model",
    "physics",
    "stages",
    "effects",
    "pipeline.py",
    "sweep/evaluate.py",
    "analyses/explain.py",  # the records' limited_by (issue 15)
)


@functools.cache
def model_fingerprint() -> str:
    """SHA-256 (first 12 hex) over the source of every module that computes a result."""
    root = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for part in MODEL_PARTS:
        p = root / part
        files = sorted(p.rglob("*.py")) if p.is_dir() else [p]
        for f in files:
            h.update(str(f.relative_to(root)).encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:12]
