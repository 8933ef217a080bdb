# The documentation site: `pip install ".[docs]" && mkdocs serve` (or `mkdocs build --strict`,
# as CI does). Pages are plain Markdown in docs/ with relative links; a page not listed in `nav`
# still builds (mkdocs only notes it): add it below, under the section it belongs to.
site_name: uamsim
site_description: Evaluate eVTOL aircraft inside simulated Urban Air Mobility traffic
docs_dir: docs
repo_name: uamsim

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    - scheme: default
      primary: indigo

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - "Tutorial: the Python API": tutorial.md
  - Configuration (scenario reference): configuration.md
  - Outputs (tables and columns): outputs.md
  - Stages:
      - Traffic: traffic.md
      - UTM alternatives and compare: traffic_alternatives.md
      - Vertiports and terminal operations: vertiports.md
      - Envelope and wind: envelope_wind.md
      - Dilation: dilation.md
      - Performance evaluation: performance.md
      - Sensitivity and margins: sensitivity.md
      - Observed flights (tracks) and export: tracks.md
      - Report: report.md
  - Sweeps: sweep.md
  - API reference:
      - api/scenario.md
      - api/traffic.md
      - api/dilation.md
      - api/vehicles.md
      - api/performance.md
      - api/report.md
      - api/sweep.md
      - api/io.md
  - Project:
      - Benchmarks: benchmarks.md
      - Changelog: changelog.md

hooks:
  - mkdocs_hooks.py   # the docstrings' Sphinx roles (:func:`x`) shown as code

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]   # the repository root: BENCHMARKS.md and CHANGELOG.md are included
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            merge_init_into_class: true
            separate_signature: true
            show_signature_annotations: true
            docstring_section_style: list

validation:
  links:
    not_found: warn
    absolute_links: info
    unrecognized_links: warn
    anchors: warn
exclude_docs: |
  *.py
