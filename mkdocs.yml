site_name: carving
site_description: A fast, validated simulator of Komissarov's model of carving turns in alpine skiing
docs_dir: docs
site_dir: site
strict: true
# Pages as name.html with relative links, so that the built site (404 page included) also
# works opened from disk (file://), with no server.
use_directory_urls: false

theme:
  name: material
  font: false            # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
  palette:
    primary: indigo

# The validation page and the gallery are generated at build time from the code (docs/hooks.py).
hooks:
  - docs/hooks.py
exclude_docs: |
  hooks.py
  griffe_sphinx_roles.py

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The model:
      - Equations: model.md
      - Where the paper is ambiguous: ambiguities.md
      - Published results: published-results.md
  - User guide:
      - Command line: cli.md
      - Python API: python-api.md
      - Measured runs (tracks): tracks.md
      - Courses and course setting: courses.md
      - Web explorer: web.md
      - Parameter studies: studies.md
      - Finite transitions: transitions.md
      - Terrain (varying slope, take-off): terrain.md
      - Angulation schedules: angulation-schedules.md
  - Gallery of the paper's figures: gallery.md
  - Validation report: validation.md
  - API reference:
      - Overview: reference/index.md
      - Model: reference/model.md
      - Analyses: reference/analysis.md
      - Figures: reference/figures.md
      - Courses: reference/courses.md
      - Studies: reference/studies.md
      - Tracks: reference/tracks.md
      - Web explorer: reference/web.md
      - Plotting and files: reference/plotting-io.md
      - Numerical core: reference/core.md

markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - attr_list
  - md_in_html
  - tables
  - pymdownx.details
  - pymdownx.highlight:
      pygments_lang_class: true   # code blocks carry their language (class="language-sh")
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true

extra_css:
  - stylesheets/extra.css

# MathJax is bundled into the site by docs/hooks.py (on_post_build) from the
# django-static-mathjax package: no CDN, formulas render offline.
extra_javascript:
  - javascripts/mathjax.js
  - javascripts/mathjax/tex-chtml-full.js

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            extensions:
              - docs/griffe_sphinx_roles.py:SphinxRoles
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            heading_level: 2
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
