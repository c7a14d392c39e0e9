# The same checks as .ci/run, before each commit: `pre-commit install` once (pre-commit is in
# requirements.txt); `pre-commit run --all-files` to check everything.  The hooks use the
# project's own pinned tools in .venv, so that a commit is checked exactly as CI checks it.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types: [python]
      - id: mypy
        name: mypy (src/)
        entry: .venv/bin/mypy
        language: system
        pass_filenames: false
        files: ^src/
      - id: notebooks-paired
        name: the book's chapters and their notebook twins have the same cells
        entry: .venv/bin/python -m pytest -q -p no:cacheprovider tests/test_notebooks_paired.py
        language: system
        pass_filenames: false
        files: ^(book|notebooks)/
