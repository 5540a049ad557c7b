site_name: Deep-VOI search
site_description: A cop, a robber and a human in the Fleming building
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
markdown_extensions:
  - tables
  - toc:
      permalink: true
exclude_docs: |
  benchmarks/
  gridworld/*.json
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
nav:
  - Home: index.md
  - Usage: usage.md
  - The search: search.md
  - Questions worth asking: questions.md
  - The deep VOI estimator:
      - How it is built: learned.md
      - Results: RESULTS.md
      - Exact VOI past 16 questions: voi_scaling.md
  - Estimation: estimation.md
  - Guards: guards.md
  - Play the guard: person.md
  - Benchmarks and sweeps: benchmarks.md
  - Bad input and faults: faults.md
  - Layout: layout.md
