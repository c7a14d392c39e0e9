# Jupyter Book 1 (Sphinx) configuration of the coordlearn book.
# Build from the repository root:   jupyter-book build . -W --keep-going
# (`-W` turns every Sphinx warning into an error: the build must stay warning-free.)

title: "Multiagent learning of coordination: a literate reproduction"
author: The coordlearn project
copyright: "2025"
logo: ""

# The chapters are the MyST Markdown notebooks in book/ (jupytext md:myst, the source of
# truth).  Their executed .ipynb twins live in notebooks/ (scripts/sync_notebooks.py) for
# nbval; they must never be read by the book, or every chapter would exist twice.
only_build_toc_files: true   # a file that is not in _toc.yml is not part of the book
exclude_patterns:
  - _build
  - .venv
  - "**/.venv"
  - venv
  - notebooks
  - results
  - data
  - src
  - tests
  - scripts
  - benchmarks
  - build
  - dist
  - "*.egg-info"
  - .git
  - .ci
  - .pytest_cache
  - .hypothesis
  - "**.ipynb_checkpoints"
  - README.md
  - Thumbs.db
  - .DS_Store

execute:
  # `force`: every chapter that Sphinx reads is executed from scratch; `cache` would instead
  # reuse stored outputs, keyed on the notebook's code cells only, so after an edit of
  # src/coordlearn/ it would serve stale outputs.  Note that Sphinx re-reads only the pages
  # whose source changed: after changing the package (or data/), rebuild every page with
  #     jupyter-book build --all . -W --keep-going
  # (a fresh clone or `jupyter-book clean .` has the same effect).  The first four chapters
  # run in under a minute together; slow later chapters should read precomputed results
  # (results/) rather than switch this to `cache`.
  execute_notebooks: force
  timeout: 600              # seconds per cell
  allow_errors: false       # a failing cell fails the build
  stderr_output: show
  run_in_temp: false        # cells run with book/ as the working directory

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - deflist
    - dollarmath
    - linkify
    - substitution

bibtex_bibfiles:
  - references.bib

# Launch buttons (off by default): a "launch" button on every chapter that opens it on a
# JupyterHub (through nbgitpuller) or a BinderHub.  A teacher turns them on here, in one
# place: set `repository.url` to the repository the hub should clone, and `jupyterhub_url`
# (or `binderhub_url`) to the hub, then rebuild the book.  The hub needs the packages of
# requirements.txt (jupytext among them, for the chapters' MyST sources) and this package
# (`pip install .`); README.md, "Launch buttons", says more.
repository:
  url: ""                    # e.g. https://github.com/<owner>/coordlearn
  path_to_book: ""           # the chapters are at book/ from the repository's root
  branch: main

launch_buttons:
  notebook_interface: jupyterlab
  jupyterhub_url: ""         # e.g. https://hub.example.edu (your JupyterHub)
  binderhub_url: ""          # e.g. https://mybinder.org
  colab_url: ""
  thebe: false

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false
  home_page_in_navbar: true

latex:
  # sphinx-jupyterbook-latex sets Sphinx's numfig to true for every builder, HTML included,
  # which would override `numfig: false` below; the book is built as HTML only.
  use_jupyterbook_latex: false

sphinx:
  local_extensions:
    paper_numbers: book/_ext
    # a ".ipynb" entry in every chapter's download menu (the executed notebook)
    ipynb_download: book/_ext
  extra_extensions:
    # MathJax 3 copied into the build (_static/mathjax/) and loaded from there instead of a
    # CDN, so that the maths renders with no network.  The import name has hyphens, like the
    # distribution's.  tests/test_book_browser.py checks the maths in a browser with no
    # network.
    - sphinx-mathjax-offline
    # {prf:theorem}, {prf:proof}, ... and {exercise}/{solution} blocks.
    - sphinx_proof
    - sphinx_exercise
  config:
    # Figures, tables and equations carry the paper's numbers where they are the paper's
    # (Fig. 1, Table II, equation (6)), so Sphinx's automatic numbering is off; see
    # book/_ext/paper_numbers.py for how equations get their numbers.
    numfig: false
    # ... and Sphinx's own numbering of equations (which numfig would switch on) too, so that
    # the paper's equations keep the paper's numbers
    math_numfig: false
    # Markdown output of code cells (coordlearn.paper.tables.md_table) is parsed as MyST, so
    # tables come out as tables.
    nb_render_markdown_format: myst
    # Citations as (Author, year); Jupyter Book does not pass this key on from the top level.
    bibtex_reference_style: author_year
    bibtex_default_style: plain
    html_show_copyright: false
