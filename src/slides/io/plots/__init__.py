"""Plots (matplotlib, Agg), each written atomically in the format of its extension.

* :mod:`.figures` -- ``pyplot()`` and ``save_figure`` (``.png``, ``.pdf``, ``.svg``);
* :mod:`.bode` -- a machine's closed loops (``slides run --plot``);
* :mod:`.pareto` -- a ranking's Pareto front (``slides sweep``);
* :mod:`.compare` -- FRF overlays, residuals and peaks of a comparison;
* :mod:`.cutting` -- dynamic compliance, spindle map, eccentric turning, stability lobes.
"""
