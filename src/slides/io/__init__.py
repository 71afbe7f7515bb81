"""IO: files in, files out. Nothing below this layer imports it.

* :mod:`.readers` -- designs, studies, manifests and measured data, one module per format;
* :mod:`.writers` -- reports, rankings, designs, FRF exports;
* :mod:`.plots` -- matplotlib figures;
* :mod:`.outputs` -- what a command reads and may write, for the output checks;
* :mod:`.comparisons`, :mod:`.studies`, :mod:`.table41` -- the file-level twins of
  ``compare``/``diagnose``/``calibrate``, ``sweep``/``search`` and ``table``.
"""
