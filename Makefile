# Two commands for a fresh clone: `make demo` and `make test`. Both create .venv when missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test bench fmus clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/seacosim demo --output results

# SELF_CONTAINED=1: FMUs that carry their own Python and packages (README, Self-contained FMUs)
fmus: $(STAMP)
	$(BIN)/seacosim build $(if $(SELF_CONTAINED),--self-contained)

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: fmus
	for script in bench/bench_*.py; do $(BIN)/python $$script || exit 1; done

clean:
	rm -rf $(VENV) results build/fmus build/fmus3 build/systems
