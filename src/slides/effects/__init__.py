"""Switchable physical effects, one module each, registered in :mod:`.registry`."""

from slides.effects import registry

__all__ = ["registry"]
