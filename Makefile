# The two commands of the README: `make book` and `make test`.
PYTHON ?= python3.11
VENV   ?= .venv
BIN     = $(VENV)/bin
JOBS   ?= 2

.PHONY: book test lint mutation mutmut reproduce notebooks lab wheel clean

$(BIN)/.installed: pyproject.toml requirements.txt
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -r requirements.txt -e ".[test,book,envs,lint,cluster]"
	$(BIN)/python -m coordlearn.warm
	touch $@

# Tables II and III under both readings at the paper's full protocol (25 runs x 10,000
# episodes, all 45 cells), and chapter 11's experiments beyond the paper (n robots, the
# delayed update of xi, CQ-learning), into the committed data/results/: the numbers depend
# only on the seed, so a reproduction that changes them shows up in `git status`.
reproduce: $(BIN)/.installed
	$(BIN)/coordlearn reproduce --reading identified --jobs $(JOBS) --curve-bin 50 --out data/results/identified
	$(BIN)/coordlearn reproduce --reading literal --jobs $(JOBS) --curve-bin 50 --out data/results/literal
	$(BIN)/python -m coordlearn.experiment.future_work all --jobs $(JOBS)

# The HTML book (every chapter executed from its MyST source; -W: warnings are errors).
book: reproduce
	$(BIN)/jupyter-book build . -W --keep-going
	@echo "The book is in _build/html/index.html"

# Re-execute the book's chapters into their committed .ipynb twins (after a change).
notebooks: $(BIN)/.installed
	$(BIN)/python scripts/sync_notebooks.py

# The package as a wheel in dist/ (for a class: `pip install "dist/coordlearn-*.whl[book]"`
# runs any downloaded chapter, README "A chapter on its own").
wheel: $(BIN)/.installed
	$(BIN)/pip wheel --no-deps -w dist .

# JupyterLab with the chapters (open them with "Open With > Jupytext Notebook").
lab: $(BIN)/.installed
	$(BIN)/jupyter lab book

# Lint (ruff), formatting (ruff format) and types (mypy on src/): what .ci/run checks first.
lint: $(BIN)/.installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# Unit tests, the committed notebooks re-executed and compared (nbval), the pairing check,
# on JOBS worker processes (pytest-xdist; --dist loadscope keeps each test file, and each
# notebook's cells, together on one worker, in order).
# The browser test needs Chromium: installed first where it is missing and apt-get can (as
# root), else one line says what to do (scripts/ensure_chromium.py).
test: $(BIN)/.installed
	$(BIN)/python scripts/ensure_chromium.py
	$(BIN)/python -m pytest -n $(JOBS) --dist loadscope tests --nbval notebooks

# The hand list of meaningful changes to the learners' updates and the claims, each in a
# temporary copy: every one must make a test fail (scripts/mutation_check.py; CI runs it).
mutation: $(BIN)/.installed
	$(BIN)/python scripts/mutation_check.py

# mutmut on the pure-Python modules ([tool.mutmut] in pyproject.toml) and its kill rate: the
# full check, about half an hour on two cores (not run by CI).
mutmut: $(BIN)/.installed
	rm -rf mutants
	COORDLEARN_DATA=$(CURDIR)/data $(BIN)/mutmut run --max-children $(JOBS) > mutants.log 2>&1 || true
	$(BIN)/python scripts/mutmut_summary.py

clean:
	rm -rf _build
