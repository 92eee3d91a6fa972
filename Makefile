# Two entry points for a fresh machine: `make demo` and `make test`.
# Each creates .venv if it is missing and installs the project into it.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed

.PHONY: demo test validate bench venv clean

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

test: $(STAMP)
	$(BIN)/python -m pytest -q

validate: $(STAMP)
	$(BIN)/ridsim validate

bench: $(STAMP)
	$(BIN)/ridsim bench

clean:
	rm -rf $(VENV) results/*.h5 results/*.png results/*.gif results/*.md
