# equivsys — every target bootstraps .venv when it is missing.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
BASE   := $(VENV)/.installed-stamp
DEV    := $(VENV)/.installed-dev-stamp
OUT    ?= results

.PHONY: demo test docs typecheck bench lint clean

# equivsys and its four dependencies (numpy, scipy, numba, matplotlib): what `make demo` needs
$(BASE): pyproject.toml
	@echo "==> creating $(VENV) and installing equivsys with numpy, scipy, numba and matplotlib"
	@echo "    (a few minutes the first time; pip reports each package as it goes)"
	test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install -e .
	touch $@

# the [dev] extra: pytest, xdist, hypothesis, ruff, mypy, hatchling and the cross-checks
# (padasip, python-control with slycot, dask) that `make test` runs
$(DEV): $(BASE)
	@echo "==> installing the [dev] extra into $(VENV) (what make test needs)"
	$(PY) -m pip install -e '.[dev]'
	touch $@

# the [docs] extra: Sphinx, numpydoc, MyST and the furo theme
DOCS   := $(VENV)/.installed-docs-stamp
$(DOCS): $(BASE)
	@echo "==> installing the [docs] extra into $(VENV) (what make docs needs)"
	$(PY) -m pip install -e '.[docs]'
	touch $@

demo: $(BASE)
	@echo "==> 1/4 section VI-B: the spacecraft model-building run -> $(OUT)/spacecraft-model-building/"
	$(PY) -m equivsys run spacecraft-model-building --out $(OUT)/spacecraft-model-building
	@echo "==> 2/4 Table 6.1 beside the thesis -> $(OUT)/table-6.1.md"
	$(PY) -m equivsys reproduce table-6.1 --out $(OUT)
	@echo "==> 3/4 section III-A-1: the first-order LMS demonstration -> $(OUT)/first-order-demo/"
	$(PY) -m equivsys run first-order-demo --out $(OUT)/first-order-demo
	@echo "==> 4/4 Table 3.2 beside the thesis -> $(OUT)/table-3.2.md"
	$(PY) -m equivsys reproduce table-3.2 --out $(OUT)
	@echo "==> done: everything is in $(OUT)/; the command line is $(VENV)/bin/equivsys"

test: $(DEV)
	$(VENV)/bin/ruff check src tests benchmarks research
	$(VENV)/bin/mypy
	$(PY) -m pytest -q -n 2 --dist loadfile --doctest-modules src/equivsys tests

# the site: docs/_build/html, every warning an error (the tutorials run on the first build and
# are reused while neither they nor the package change)
docs: $(DOCS)
	@echo "==> building the site with Sphinx (the tutorials run first, then the pages: a few minutes the first time)"
	$(PY) -m sphinx -b html -W --keep-going -q docs docs/_build/html
	@echo "==> the site is in docs/_build/html (open docs/_build/html/index.html)"

typecheck: $(DEV)
	$(VENV)/bin/mypy

bench: $(DEV)
	$(PY) benchmarks/run.py

lint: $(DEV)
	$(VENV)/bin/ruff check src tests benchmarks research

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache .mypy_cache docs/_build docs/api docs/gallery
