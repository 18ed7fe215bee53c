# Table of contents (Jupyter Book v1). Chapters are numbered across parts (figures: Fig. 3.2). Every .ipynb listed here is executed by `make test`.
format: jb-book
root: book/intro
parts:
  - caption: Foundations
    numbered: true
    chapters:
      - file: book/hdc_basics
      - file: book/vpr_retrieval
  - caption: The method
    numbered: true
    chapters:
      - file: book/hops
      - file: book/hops_fusion
      - file: book/hops_regimes
      - file: book/scaling
      - file: book/scaling_cost
      - file: book/scaling_index
  - caption: Applications
    numbered: true
    chapters:
      - file: book/projection
      - file: book/synthetic
      - file: book/landmarks
      - file: book/identification
  - caption: Extensions
    numbered: true
    chapters:
      - file: book/beyond
      - file: book/findings
  - caption: Back matter
    chapters:
      - file: book/notation
      - file: book/references
  - caption: Appendix
    chapters:
      - file: book/api/index
        sections:
          - file: book/api/core
          - file: book/api/data
          - file: book/api/experiments
          - file: book/api/report
