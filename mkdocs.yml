site_name: qfree
site_description: A physics-simulated mobile-robot testbed for motion planning, with proofs that the motion stayed in Q_free.
docs_dir: docs
site_dir: site
exclude_docs: |
  *.py
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
hooks:
  - docs/hooks.py
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - docs/griffe_doctest.py:DoctestFences
            show_source: false
            show_if_no_docstring: true
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            docstring_style: sphinx
            filters: ["!^_"]
            show_submodules: false
            separate_signature: true
            line_length: 100
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    anchors: warn
nav:
  - Home: index.md
  - Tutorial:
      - A first run: tutorial/first-run.md
      - A first comparison: tutorial/first-comparison.md
      - A first regression test: tutorial/first-regression-test.md
  - How-to:
      - Scenes: howto/scenes.md
      - Wrong maps, noise, moving obstacles: howto/wrong-maps.md
      - Sweeps on a cluster: howto/cluster.md
      - Polygon robots: howto/polygon-robots.md
      - The BARN benchmark: howto/barn.md
      - ROS 2 bags, Foxglove and observers: howto/bags.md
      - The env, with Stable-Baselines3: howto/env.md
  - How it works: design.md
  - Measured results: results.md
  - Known limits: limits.md
  - Glossary: glossary.md
  - Reference:
      - Command line: reference/cli.md
      - The JSON report: reference/report.md
      - planner: reference/planner.md
      - sim: reference/sim.md
      - sim.world: reference/sim-world.md
      - sim.proofs: reference/sim-proofs.md
      - sim.output: reference/sim-output.md
      - sim.control: reference/sim-control.md
      - sim.agents: reference/sim-agents.md
      - sim.env: reference/sim-env.md
      - sim.episode: reference/sim-episode.md
      - sim.experiments: reference/sim-experiments.md
      - sim.benchmarks: reference/sim-benchmarks.md
      - sim.cli: reference/sim-cli.md
  - Development: development.md
