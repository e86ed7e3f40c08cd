# Two commands for a new user (README):  make demo   and   make test
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed

.PHONY: demo test install fmus clean

$(PY):
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip

$(STAMP): pyproject.toml | $(PY)
	$(PY) -m pip install --quiet -e '.[test,tools]'
	touch $(STAMP)

install: $(STAMP)

fmus: $(STAMP)
	$(VENV)/bin/auvbf build --out dist

demo: fmus
	$(VENV)/bin/auvbf simulate slope --engine fmu --out out/slope
	@echo "demo: results.csv, summary.json and figures (*.png) are in out/slope/; FMUs in dist/"

test: $(STAMP)
	$(PY) -m pytest -q

clean:
	rm -rf dist out build *.egg-info .pytest_cache
