site_name: grac
site_description: Verification and design of the robust adaptive power-system controller of Jiang et al. (1994)
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - admonition
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.superfences
  - pymdownx.snippets:
      check_paths: true
      base_path: !relative $config_dir
extra_javascript:
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Python tutorial: tutorial.md
  - Conventions and units: conventions.md
  - Network and operating point: network.md
  - Proofs: proofs.md
  - Bounds and gains: bounds-and-gains.md
  - Machine models: machine-models.md
  - Simulation: simulation.md
  - Reproducing the paper: reproduce-paper.md
  - Linearisation and modes: modes.md
  - Certificates: certificates.md
  - Contingency studies: contingencies.md
  - Scenarios: scenarios.md
  - Certified regions and clearing times: certified-clearing.md
  - Gain design: design.md
  - API reference:
      - Cases: api/cases.md
      - Network: api/network.md
      - Symbolic proofs: api/proofs.md
      - Bounds and gains: api/bounds.md
      - Simulation: api/simulation.md
      - Linearisation and modes: api/linear.md
      - Certificates: api/certificates.md
      - Contingency studies: api/contingency.md
      - Certified clearing: api/certified_clearing.md
      - Gain design: api/design.md
exclude_docs: |
  generated/
