site_name: jaxdsmc
site_description: JAX-vectorised, differentiable DSMC for granular gases (homogeneous cooling, steady representation, Green-Kubo transport)
docs_dir: docs
site_dir: site
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - toc.follow
    - content.code.copy

nav:
  - Home: index.md
  - Quickstart: quickstart.md
  - Commands: commands.md
  - Physics and theory: physics.md
  - Method and code map: method.md
  - Validation: validation.md
  - Velocity correlations against N: j2.md
  - Uniform shear flow: shear.md
  - Heat flux by force response: heat_response.md
  - The gas in a box: box.md
  - The cooling gas in the box: box_cooling.md
  - Performance: performance.md
  - Reliability: reliability.md
  - Running on many processes: distributed.md
  - Differentiability and calibration: differentiability.md
  - Tests and benchmarks: testing.md
  - API reference: api.md

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - pymdownx.betterem:
      smart_enable: all
  - pymdownx.superfences
  - pymdownx.highlight

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            allow_inspection: false
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            heading_level: 3
            show_submodules: false
