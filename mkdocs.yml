# The documentation site: .venv/bin/mkdocs build --strict (CI runs it; warnings are errors).
site_name: darepro
site_description: >-
  A reproduction of "Information Gain Is Not All You Need" (Ericson, Pedro, Jensfelt, 2025):
  a 2D exploration simulator, the paper's planners, and a workflow that regenerates every
  table and figure beside the paper's numbers.
docs_dir: docs
site_dir: site
strict: true
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
  generate.py
  rerun_screenshot.py

theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
    - toc.follow

nav:
  - Home: index.md
  - User guide:
      - The simulator: simulator.md
      - Configuration reference: configuration.md
      - Planners: planners.md
      - Maps and floor plans: maps.md
      - Recordings: recordings.md
      - Your own experiment: experiment.md
      - The map study: study.md
  - Reproduction:
      - The workflow and clusters: workflow.md
      - Protocols and the ablation: protocols.md
      - Deviations from the paper: deviations.md
      - Benchmarks: benchmarks.md
  - API reference:
      - darepro: api/index.md
      - darepro.world: api/world.md
      - darepro.sim: api/sim.md
      - darepro.sim.planners: api/planners.md
      - darepro.analysis: api/analysis.md
      - Edge modules: api/edge.md
  - Changelog: changelog.md

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  # the top-level API (api/index.md) is also on its module's page: link to the nearer one
  - autorefs:
      resolve_closest: true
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
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            heading_level: 2
            # Sphinx roles and literal blocks of the docstrings as Markdown (docs/hooks.py)
            extensions:
              - docs/hooks.py:SphinxRoles

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
