site_name: mitlnav
site_description: Plan, simulate and check robot navigation missions written in MITL
docs_dir: docs
strict: true
exclude_docs: |
  *.py
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
    - search.highlight
nav:
  - Home: index.md
  - Install: install.md
  - Tutorial: tutorial.md
  - Guide:
      - The spec language: language.md
      - Worlds and robots: worlds.md
      - Running on a robot: robot.md
      - Sweeps and Dask: sweeps.md
      - Robot logs and bags: logs.md
      - Trap-free navigation: guidance.md
  - Background:
      - Semantics: semantics.md
      - Numerics: numerics.md
      - The paper: paper.md
      - Design: design.md
  - Studies and benchmarks: studies.md
  - Reference:
      - Command line: cli.md
      - Python API: api.md
  - Changelog: changelog.md
markdown_extensions:
  - tables
  - toc:
      permalink: true
      slugify: !!python/object/apply:pymdownx.slugs.slugify {kwds: {case: lower}}
  - admonition
  - attr_list
  - mkdocs-click
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/griffe_roles.py:SphinxRoles
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            filters: public
            show_if_no_docstring: false
            heading_level: 3
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
