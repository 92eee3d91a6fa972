# Two entry points for a fresh machine: `make demo` and `make test`.
# Each creates .venv if it is missing and installs the project into it.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test matrix fuzz validate bench venv clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

demo: $(STAMP)
	mkdir -p results
	$(BIN)/ridsim simulate m113a1-B --model III --course half-round-6in --speed 14.3 --t-end 2.5 \
	    --out results/demo.h5 --plot results/demo.png

# one pytest-xdist worker per core: the tests are independent, and the compile cache's atomic
# writes let two workers build the same model at once
test: $(STAMP)
	$(BIN)/python -m pytest -q -n auto

# The full acceptance matrix of the bundled vehicles: every vehicle x MODEL x wheel model x track
# model over the 6" obstacle (972 runs). On CasADi's VM (no compile per case), one worker per core:
# about half a core-hour (16 minutes on two cores), so it is not part of `make test`.
matrix: $(STAMP)
	RIDSIM_FULL_MATRIX=1 RIDSIM_COMPILE=0 $(BIN)/python -m pytest -q -n auto \
	    tests/test_bundled_vehicles.py -k crosses_its_course

# 5 000 new mutated inputs from a fresh seed, printed (vehicle files, damaged bytes, course CSVs
# and names through the real prepare, seeds, study files that run, damaged archives, command
# lines): each must be refused with one line or accepted and sane (tests/test_fuzz.py);
# RIDSIM_FUZZ_SEED=N draws the same inputs again. `make test` runs a fixed and a daily sample.
fuzz: $(STAMP)
	RIDSIM_FUZZ_RANDOM=1 RIDSIM_FUZZ_EXAMPLES=625 $(BIN)/python -m pytest -q -s tests/test_fuzz.py

validate: $(STAMP)
	$(BIN)/ridsim validate

bench: $(STAMP)
	$(BIN)/ridsim bench

clean:
	rm -rf $(VENV) results/*.h5 results/*.png results/*.gif results/*.md
