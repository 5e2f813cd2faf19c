# The documentation site and its API reference: `mkdocs build --strict` (pip install -e '.[docs]').
# tests/test_docs_build.py builds it with warnings as errors, so a broken link, anchor or cross-reference fails CI.
site_name: satplanner
docs_dir: docs
site_dir: build/site
strict: true
theme:
  name: mkdocs
exclude_docs: |
  _ext/
hooks:
  - docs/_ext/api_pages.py   # `::: PACKAGE.*` on an API page: every module of PACKAGE it does not name
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
  not_found: warn
nav:
  - Home: index.md
  - Reference:
      - Concepts: concepts.md
      - Command line: cli.md
      - Python: python.md
      - File formats: formats.md
      - Planner specs: specs.md
      - The agent: agent.md
      - LLM reasoners: llm.md
      - Baselines: baselines.md
      - Real-time and RL baselines: baselines-realtime.md
      - The benchmark: benchmark.md
      - The robot: robot.md
      - The robot protocol: protocol.md
  - API reference:
      - Overview: api/index.md
      - Foundation: api/foundation.md
      - World: api/world.md
      - Sim: api/sim.md
      - Agent: api/agent.md
      - LLM: api/llm.md
      - Learning: api/learning.md
      - Planners: api/planners.md
      - Robot: api/robot.md
      - Bench: api/bench.md
  - Results:
      - Tables I and II: results/benchmark.md
      - The agent's settings: results/agent.md
      - Complexity: results/complexity.md
      - Speed: results/speed.md
      - Baselines: results/baselines.md
      - Language models: results/llm.md
      - The robot: results/robot.md
      - Faults: results/faults.md
      - Mutation testing: results/mutation.md
plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: null
            extensions:
              - docs/_ext/sphinx_roles.py:SphinxRoles
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            show_submodules: false
            filters: ["!^_"]
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
