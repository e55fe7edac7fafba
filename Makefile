# The two set-up commands of the README: `make demo` and `make test`.
# Both create .venv in the repository root (if missing) and install rumbo into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench venv clean data

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/rumbo demo

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/python benchmarks/fit_speed.py

# Regenerate the bundled demo recording (a test checks the shipped file matches).
data: $(STAMP)
	$(BIN)/python tools/make_demo_data.py

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache rumbo-demo
