"""A case: one design to evaluate, keyed by a hash of its validated content."""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from typing import Any

from slides.model.design import Machine


def design_key(machine: Machine) -> str:
    """SHA-256 (first 16 hex) of the validated design, name and description excluded.

    Two cases with the same physics share a key, so a resumed or re-labelled study
    never evaluates the same design twice.
    """
    data = machine.model_dump(mode="json", exclude={"name", "description"})
    text = json.dumps(data, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Case:
    """One design of a study; ``machine`` is None when it failed validation."""

    key: str
    label: str
    machine: Machine | None
    variables: dict[str, Any] = field(default_factory=dict)
    error: str | None = None
