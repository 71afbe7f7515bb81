"""Readers, one module per format; every problem is one line naming the file and where.

* :mod:`.yaml_files` -- YAML mappings (UTF-8, a duplicate key refused);
* :mod:`.designs` -- design files (``extends:`` resolved, then validated);
* :mod:`.study` -- study files;
* :mod:`.manifest` -- a measurement manifest and every data file it lists;
* :mod:`.csv_rows` -- CSV rows and cells, shared by the CSV readers;
* :mod:`.csv_tables` -- FRF, peak and mode tables (CSV);
* :mod:`.uff` -- a universal file's dataset 58 (pyuff);
* :mod:`.traces` -- excitation/response traces, turned into FRFs by H1;
* :mod:`.frf_export` -- an FRF file ``slides export-frf`` wrote.
"""
