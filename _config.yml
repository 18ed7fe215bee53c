# Jupyter Book v1 configuration (jupyter-book>=1.0.4.post1,<2).
title: "HOPS, one place signature: an executable book"
author: The hopslite authors
copyright: "2026"
logo: ""
only_build_toc_files: true
exclude_patterns:
  - .venv
  - _build
  - _test_book
  - student
  - .pytest_cache
  - "**/.pytest_cache"
  - .hypothesis
  - "**/.hypothesis"
  - "**/.ipynb_checkpoints"
  - "*.egg-info"
  - README.md
  - docs
  - data_scripts
  - benchmarks
  - tests
  - tools

execute:
  # Chapters are executed when the book is built; outputs are cached in _build/.
  execute_notebooks: cache
  timeout: 900
  allow_errors: false

parse:
  myst_enable_extensions:
    - amsmath
    - dollarmath
    - colon_fence
    - deflist
    - substitution

sphinx:
  extra_extensions:
    - sphinx_exercise
    - sphinx_togglebutton
    - sphinxcontrib.bibtex
    - sphinx-mathjax-offline  # MathJax served from _static: equations render offline
    # The appendix (book/api/): the API reference, from the package's NumPy-style docstrings.
    - sphinx.ext.autodoc
    - sphinx.ext.napoleon
  # book/_ext/bib_labels.py: the pybtex style "author_year", whose bibliography labels
  # ("Malone et al., 2025") match the author-year citations in the text.
  # book/_ext/numpy_returns.py: a Returns section written as a sentence over several
  # lines stays a sentence in the API reference (napoleon would split it into values).
  local_extensions:
    bib_labels: book/_ext
    numpy_returns: book/_ext
  config:
    bibtex_bibfiles: ["book/references.bib"]
    bibtex_reference_style: author_year
    bibtex_default_style: author_year
    # The book's CSS (legible captions, scrolling tables and equations, Jupyter-only lines).
    html_static_path: ["book/_static"]
    html_css_files: ["hops.css"]
    # Table captions above their scrolling box (hops.js), so a wide table never cuts them.
    html_js_files: ["hops.js"]
    nb_execution_raise_on_error: true
    numfig: true
    math_numfig: true
    html_show_copyright: false
    suppress_warnings: ["mystnb.unknown_mime_type"]
    # hopslite.report.markup tables carry text/html (Jupyter) and text/markdown (a MyST
    # {table} directive, numbered): the book renders the Markdown, parsed as MyST.
    nb_mime_priority_overrides: [["*", "text/markdown", 1]]
    nb_render_markdown_format: myst
    # The API reference: members in source order, signatures without type hints (the
    # docstrings give types and shapes), constants without their (long) values.
    autodoc_member_order: bysource
    autodoc_typehints: none
    autodoc_default_options: {"no-value": true}
    napoleon_google_docstring: false
    napoleon_custom_sections: ["Return value", "Yielded value"]  # book/_ext/numpy_returns.py

# The book's public home. Launch buttons (Colab, Binder) open the chapters from it, and
# every chapter's first code cell installs hopslite from it when it is missing there.
# A fork changes this URL, then runs `python tools/setup_cell.py` (a test checks).
repository:
  url: https://github.com/hopslite/hops-book
  path_to_book: ""
  branch: main

html:
  use_repository_button: true
  use_issues_button: true
  use_edit_page_button: false
  home_page_in_navbar: true

launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: https://mybinder.org
  colab_url: https://colab.research.google.com
