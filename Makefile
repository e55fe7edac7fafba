# The two set-up commands of the README: `make demo` and `make test`.
# Both create .venv in the repository root (if missing) and install rumbo into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench venv clean data images vectors c-test c-bench

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/rumbo demo

test: $(STAMP) c-test
	$(BIN)/python -m pytest -q

# The C library: strict warnings (-Werror), then AddressSanitizer + UndefinedBehaviorSanitizer,
# then the same for the online calibrator's straight-line path (cores without SIMD, -Os);
# each build runs the shared test vectors (and the examples).
C_BUILD := build/c
c-test:
	cmake -S c -B $(C_BUILD)/strict -G Ninja -DCMAKE_BUILD_TYPE=Release > /dev/null
	cmake --build $(C_BUILD)/strict > /dev/null
	cd $(C_BUILD)/strict && ./RumboTests && ./Heading > /dev/null
	cmake -S c -B $(C_BUILD)/sanitize -G Ninja -DCMAKE_BUILD_TYPE=Debug -DRUMBO_SANITIZE=ON > /dev/null
	cmake --build $(C_BUILD)/sanitize > /dev/null
	cd $(C_BUILD)/sanitize && ./RumboTests && ./Heading > /dev/null
	cmake -S c -B $(C_BUILD)/scalar -G Ninja -DCMAKE_BUILD_TYPE=Debug -DRUMBO_SANITIZE=ON -DCMAKE_C_FLAGS=-DRUMBO_ONLINE_CALIBRATOR_VECTORISED=0 > /dev/null
	cmake --build $(C_BUILD)/scalar > /dev/null
	cd $(C_BUILD)/scalar && ./RumboTests

# Instructions per sample (valgrind callgrind) and code size of the C library.
c-bench: $(STAMP)
	$(BIN)/python benchmarks/c_cost.py

# Regenerate the cross-language test vectors (a test checks the committed ones match).
vectors: $(STAMP)
	$(BIN)/python tools/make_vectors.py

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
