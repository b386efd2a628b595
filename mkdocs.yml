# The documentation site: `make docs` builds it into site/ (mkdocs-material); the tests build it with --strict,
# so a broken link, anchor or API reference fails CI.
site_name: deepcurrents
site_description: Neural currents for surfaces with boundary (an independent implementation of DeepCurrents)
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features: [navigation.sections, content.code.copy]
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: null
            show_source: false
            show_root_heading: true
            members_order: source
# The tables and pictures the results page links to (not pages of their own).
not_in_nav: |
  /tables/
validation:
  links:
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
  omitted_files: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Data: data.md
  - Applications:
      - Minimal surfaces: minimal-surfaces.md
      - Reconstruction: reconstruction.md
      - Shape spaces: shape-spaces.md
      - Stitched bodies: stitching.md
      - The planar case: planar.md
  - The viewer: viewer.md
  - Configuration: configuration.md
  - Presets: presets.md
  - Reproducing the paper: reproducing.md
  - Results: results.md
  - Benchmarks: benchmarks.md
  - Reliability: reliability.md
  - Troubleshooting: troubleshooting.md
  - Architecture: architecture.md
  - API reference: api.md
  - Lab notebook (archived): notebook/index.md
