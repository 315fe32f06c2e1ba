site_name: slabtrack
site_description: Low-carbon design of two-layer concrete slab track for high-speed railways
repo_url: https://github.com/slabtrack/slabtrack
docs_dir: docs
site_dir: site
strict: true
# the generator of config_reference.md is a script, not a page
exclude_docs: |
  gen_config_reference.py

theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy

nav:
  - Home: index.md
  - User guide: user_guide.md
  - Python API: api.md
  - Configuration reference: config_reference.md
  - Architecture: architecture.md
  - Models:
      - Static design method: static_method.md
      - Reinforced-concrete panel: rc_model.md
      - Finite-element track: fe_model.md
      - Modal basis: modal.md
      - Vehicle-track dynamics: dynamics.md
      - Stresses: stress.md
      - Design under dynamic constraints: design.md
  - Verification: verification.md

markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 3
