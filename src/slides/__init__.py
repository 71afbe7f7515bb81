"""slides: design-cycle tool for machine-tool cross-slides (two stacked ball-screw drives)."""

__version__ = "0.1.0"
