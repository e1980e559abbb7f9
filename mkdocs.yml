site_name: gptc-fmi
site_description: Global predefined-time control (Ding, Shi & Wei, Aerospace 2025) as FMI 2.0 co-simulation blocks
docs_dir: docs
strict: true
validation:  # strict: each of these fails the build
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: null
            show_submodules: true
            show_source: false
            show_root_heading: true
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Scenarios and the master: scenarios.md
  - FMUs:
      - The blocks: fmus.md
      - FMUs in other hosts: interop.md
      - Native FMUs: native.md
  - The paper:
      - "Sec. 4.1: the chain": sec41.md
      - "Sec. 4.2: the aircraft": aircraft.md
      - Equations: equations.md
      - Modelling choices: modelling.md
  - Studies:
      - Comparison: comparison.md
      - The global claim: global-domain.md
      - Sensitivity to T: sensitivity.md
      - Guarantee report: guarantee.md
      - Tuning aid: tuning.md
      - Sweeps: sweep.md
  - Errors: errors.md
  - Speed: speed.md
  - API reference:
      - master: api/master.md
      - gptc: api/gptc.md
      - gptc_fmi: api/gptc_fmi.md
      - native_fmu: api/native_fmu.md
      - gptc_studies: api/gptc_studies.md
  - Changelog: changelog.md
