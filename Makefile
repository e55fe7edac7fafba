# The two set-up commands of the README: `make demo` and `make test`.
# Both create .venv in the repository root (if missing) and install rumbo into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench venv clean data images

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

# Regenerate the README's images from 'rumbo demo' (its report figures).
README_IMAGES := raw-ellipsoid calibrated-sphere
images: $(STAMP)
	$(BIN)/rumbo demo --output-dir build/demo-images --quiet > /dev/null
	mkdir -p docs/images
	for name in $(README_IMAGES); do cp build/demo-images/figures/$$name.png docs/images/$$name.png; done

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache rumbo-demo
