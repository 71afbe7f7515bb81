"""Writers of text files, each written atomically (:func:`slides.files.atomic_write`).

* :mod:`.report` -- a run's report as text and JSON-ready dicts (``slides run``);
* :mod:`.results` -- a ranking as CSV and Markdown (``slides sweep``);
* :mod:`.design` -- design files: a design as YAML, the calibrated design;
* :mod:`.frf_export` -- a tool-point FRF for chatter tools (``slides export-frf``).
"""
