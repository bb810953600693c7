# Two entry points for a fresh machine; each creates .venv and installs what it needs.
#   make demo   the main job: the paper's finger tracking eq. (10) in MuJoCo, writing a recording
#   make test   the whole test suite
PYTHON ?= python3
VENV := .venv
BASE := $(VENV)/.installed-base
STAMP := $(VENV)/.installed-test

.PHONY: demo test lint bench figures clean

# the demo needs the package alone; the tests need the test extra (pytest, xdist, Ray, mink, ...)
$(BASE): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(VENV)/bin/pip install --quiet --upgrade pip
	$(VENV)/bin/pip install --quiet -e .
	touch $(BASE)

$(STAMP): $(BASE)
	$(VENV)/bin/pip install --quiet -e '.[test]'
	touch $(STAMP)

demo: $(BASE)
	$(VENV)/bin/handsim run scenarios/paper_curve.toml --out runs/paper_curve-$$(date +%Y%m%d-%H%M%S)

test: $(STAMP)
	$(VENV)/bin/python -m pytest -q -n auto --dist loadgroup

lint: $(STAMP)
	$(VENV)/bin/ruff check .
	$(VENV)/bin/mypy --config-file pyproject.toml

bench: $(STAMP)
	$(VENV)/bin/pip install --quiet -e '.[test,bench]'
	$(VENV)/bin/python benchmarks/bench_startup.py
	$(VENV)/bin/python benchmarks/bench_ik.py
	$(VENV)/bin/python benchmarks/bench_run.py
	$(VENV)/bin/python benchmarks/bench_grasp.py
	$(VENV)/bin/python benchmarks/bench_sweep.py
	$(VENV)/bin/python benchmarks/bench_objects.py

figures: $(STAMP)
	$(VENV)/bin/pip install --quiet -e '.[docs]'
	$(VENV)/bin/python docs/make_figures.py

clean:
	rm -rf $(VENV) runs .pytest_cache
