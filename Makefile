# The two set-up commands of the README: `make demo` and `make test`.
# Both create .venv in the repository root (if missing) and install rumbo into it.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test quick live-test lint format fuzz bench bench-check bench-write venv clean data images vectors c-test c-bench firmware arduino

$(STAMP): pyproject.toml setup.py src/rumbo/_kernels.c
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	$(BIN)/rumbo demo --force

# With a C compiler on PATH the compiled kernel (rumbo._kernels) must have been built and be in use.
test: $(STAMP) lint c-test
	RUMBO_REQUIRE_KERNEL=$$(command -v cc > /dev/null && echo 1 || echo 0) $(BIN)/python -m pytest -q --ignore=$(LIVE_BROWSER_TESTS)

# The fast tier (under a minute): lint and every test but the slow modules (tests/conftest.py
# SLOW_MODULES: C builds, servers, browsers, Dask, Monte Carlo and fuzz loops). make test runs all.
quick: $(STAMP) lint
	$(BIN)/python -m pytest -q -m "not slow" --ignore=$(LIVE_BROWSER_TESTS)

# rumbo live's page in a real browser: Playwright driving Debian's /usr/bin/chromium (about a minute;
# skipped without chromium, failed instead under RUMBO_REQUIRE_TOOLCHAINS=1). .ci/run runs it after make test.
LIVE_BROWSER_TESTS := tests/live/test_live_browser.py
live-test: $(STAMP)
	$(BIN)/python -m pytest -q $(LIVE_BROWSER_TESTS)

# ruff: lint and formatting (make format applies both).
lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

format: $(STAMP)
	$(BIN)/ruff check --fix .
	$(BIN)/ruff format .

# The fuzzers at full strength (docs/robustness.md): 10^4 damaged files per reader and
# the fuzz tests of rumbo fit (hypothesis), then atheris's coverage-guided runs per reader.
# Each atheris run stops at ATHERIS_RUNS inputs or ATHERIS_SECONDS, whichever comes first
# (inputs that make a parser loop cost the whole read limit each; the line says which), and
# fails on any input that runs longer than 60 s.
FUZZ_STAMP := $(VENV)/.fuzz-installed
FUZZ_CASES ?= 10000
ATHERIS_RUNS ?= 10000
ATHERIS_SECONDS ?= 240
ATHERIS_FORMATS := csv mongoose uquad ulog dataflash dataflash-text hdf5 ros2 matlab matlab-v73
$(FUZZ_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[fuzz]'
	touch $(FUZZ_STAMP)

fuzz: $(FUZZ_STAMP)
	mkdir -p build
	RUMBO_FUZZ_CASES=$(FUZZ_CASES) $(BIN)/python -m pytest -q -p no:cacheprovider --durations=0 tests/io/test_fuzz_readers.py tests/fit/test_fuzz.py
	passed=0; for format in $(ATHERIS_FORMATS); do \
		$(BIN)/python fuzz/atheris_readers.py $$format -atheris_runs=$(ATHERIS_RUNS) -max_total_time=$(ATHERIS_SECONDS) \
			-timeout=60 -seed=1 > build/atheris-$$format.log 2>&1 \
			|| { tail -40 build/atheris-$$format.log; echo "atheris: $$passed passed, 1 failed ($$format)"; exit 1; }; \
		done_line=$$(grep '^Done' build/atheris-$$format.log); case "$$done_line" in "Done $(ATHERIS_RUNS) in"*) budget="";; \
			*) budget=" (stopped at its $(ATHERIS_SECONDS) s)";; esac; \
		echo "atheris $$format: $$done_line$$budget"; passed=$$((passed + 1)); \
	done; echo "atheris: $$passed passed, 0 failed"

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

# The C library on microcontrollers (docs/c-library.md): ATmega328P and ATmega2560 in simavr,
# Cortex-M4F and Cortex-M0+ in qemu-system-arm; every shared vector on each, sizes, stack and
# cycles in build/firmware/report.json; then the firmware in the loop on the ATmega328P (its
# capture read by rumbo in the venv). Toolchains: tools/install_toolchains.sh (Debian).
firmware: $(STAMP) arduino
	python3 c/firmware/firmware.py --output build/firmware

# The Arduino / PlatformIO library (build/arduino/Rumbo and Rumbo.zip): c/arduino's metadata and
# examples with c/Rumbo as src/ (tests/c/test_arduino.py builds its sketches for the ATmega328P).
arduino:
	python3 c/arduino/assemble.py build/arduino

# Instructions per sample (valgrind callgrind) and code size of the C library.
c-bench: $(STAMP)
	$(BIN)/python benchmarks/c_cost.py

# Regenerate the cross-language test vectors (a test checks the committed ones match).
vectors: $(STAMP)
	$(BIN)/python tools/make_vectors.py

# The performance benchmark beside the peers (benchmarks/suite.py; prints its tables, writes nothing).
BENCH_STAMP := $(VENV)/.bench-installed
$(BENCH_STAMP): $(STAMP)
	$(BIN)/python -m pip install --quiet -e '.[bench]'
	touch $(BENCH_STAMP)

bench: $(BENCH_STAMP)
	$(BIN)/python benchmarks/suite.py

# Every benchmarks/*.py not starting with _ run end to end at its smallest size (--check: numbers not
# judged, nothing written); one that crashes or lacks data it needs (../shared/data) fails. About 1.5 minutes
# on 2 cores (benchmarks/README.md). .ci/run runs it after the tests.
bench-check: $(BENCH_STAMP)
	$(BIN)/python benchmarks/_run_all.py --check

# Every benchmark at full size, each rewriting its section of BENCHMARKS.md (--write). About 25 minutes on
# 2 cores (estimated from its parts; benchmarks/README.md): run it on an idle machine, then re-quote README.md's
# numbers where tests/test_benchmarks.py says they moved.
bench-write: $(BENCH_STAMP)
	$(BIN)/python benchmarks/_run_all.py --write

# Regenerate the bundled demo recording (a test checks the shipped file matches).
data: $(STAMP)
	$(BIN)/python tools/make_demo_data.py

# Regenerate the README's images from 'rumbo demo' (its report figures).
README_IMAGES := raw-ellipsoid calibrated-sphere
images: $(STAMP)
	$(BIN)/rumbo demo --output-dir build/demo-images --quiet --force > /dev/null
	mkdir -p docs/images
	for name in $(README_IMAGES); do cp build/demo-images/figures/$$name.png docs/images/$$name.png; done

clean:
	rm -rf $(VENV) build src/*.egg-info .pytest_cache rumbo-demo
