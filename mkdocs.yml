# The docs site: `mkdocs build --strict` (warnings are errors) into site/; CI runs it.
# Install the tools with `pip install -c .ci/constraints.txt -e ".[docs]"` (the README's
# `.[test]` install includes them). The generated blocks of the pages (command output,
# the CLI and field references) are checked by `python -m slides.readme --check README.md docs/`.
site_name: slides
site_description: Design-cycle tool for CNC cross-slides (two stacked ball-screw drives under P-PI cascade control)
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  _hooks/
hooks:
  - docs/_hooks/effects_nav.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  features:
    - navigation.sections
    - navigation.indexes
    - navigation.top
    - content.code.copy
    - search.highlight
markdown_extensions:
  - admonition
  - attr_list
  - def_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            show_signature_annotations: false
            show_if_no_docstring: false
nav:
  - Home: index.md
  - User guide:
      - Getting started: guide/index.md
      - Run one design: guide/run.md
      - Sweep a study: guide/sweep.md
      - Search: guide/search.md
      - Explain: guide/explain.md
      - Guaranteed cut-off: guide/robust.md
      - Report, table, schema: guide/report.md
      - Measured data: guide/measured.md
      - At the cutting edge: guide/cutting.md
      - Design and study files: guide/files.md
      - Errors and exit codes: guide/errors.md
  - Reference:
      - Commands: reference/cli.md
      - Design file: reference/design.md
      - Study file: reference/study.md
      - Measurement manifest: reference/manifest.md
      - Library API:
          - reference/api/index.md
          - reference/api/pipeline.md
          - reference/api/model.md
          - reference/api/io.md
          - reference/api/stages.md
          - reference/api/analyses.md
          - reference/api/sweep.md
          - reference/api/compare.md
          - reference/api/effects.md
          - reference/api/errors.md
  - Physics:
      - The model: physics/model.md
      - Constraints: physics/constraints.md
      - Table 4.1 reproduced: physics/table-4-1.md
      - Thesis errata: physics/errata.md
      - Model against measurement: physics/measurement.md
      - Structural plant: structural-plant.md
      - Closed loop: closed-loop.md
      - Tuning: tuning.md
      - Units: units.md
      - Disturbance: disturbance.md
      - Hydrostatics: hydrostatics.md
      - Cross-coupling: cross-coupling.md
      - Diagnosis: diagnose.md
      - Case store: case-store.md
  - Architecture:
      - Layers and layout: architecture/layers.md
      - The walk of one design: architecture/pipeline.md
      - State: architecture/state.md
      - Field paths: architecture/fields.md
      - Adding an effect: architecture/effects.md
      - Glossary: architecture/glossary.md
  - Benchmarks: benchmarks.md
