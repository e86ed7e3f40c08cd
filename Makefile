# Two commands for a new user (README):  make demo   and   make test
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
# test processes (pytest-xdist): the suite takes about 16 min in one process, about half on two cores
TEST_WORKERS ?= 2

.PHONY: demo test install fmus clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

# setuptools prints an informational note on every editable install (its InformationOnly "Editable
# installation ... folders with the same name as your package"), nothing this project can act on: filtered by
# its text, so a real warning of the build still shows
$(STAMP): pyproject.toml | $(PY)
	PYTHONWARNINGS="ignore:Editable installation" $(PY) -m pip install --quiet -e '.[test,tools,grids,notebooks]'
	touch $(STAMP)

install: $(STAMP)

fmus: $(STAMP)
	$(VENV)/bin/auvbf build --out dist

demo: fmus
	$(VENV)/bin/auvbf simulate slope --engine fmu --out out/slope
	@echo "demo: results.csv, summary.json and figures (*.png) are in out/slope/; FMUs in dist/"

test: $(STAMP)
	$(PY) -m pytest -q -n $(TEST_WORKERS)

clean:
	rm -rf dist out build *.egg-info .pytest_cache
