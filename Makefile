# Two commands for a fresh clone: `make demo` and `make test`. Both create .venv when missing.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: demo test test-fast bench fmus docs clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/seacosim demo --output results

# SELF_CONTAINED=1: FMUs that carry their own Python and packages (docs/guide/fmus.md, Self-contained FMUs)
fmus: $(STAMP)
	$(BIN)/seacosim build $(if $(SELF_CONTAINED),--self-contained)

# the compiled kernels FMUs carry go where `make fmus` keeps them: a second run compiles nothing
TEST_ENV := SEACOSIM_COMPILED_CACHE=$(CURDIR)/build/fmus/.compiled

test: $(STAMP)
	@echo "the whole suite: about 15 min on 2 cores (make test-fast: about 4 min)"
	$(TEST_ENV) $(BIN)/python -m pytest -q --durations=5

# every module, the slow tests left out (docs/getting-started.md)
test-fast: $(STAMP)
	@echo "every module but the slow tests: about 4 min on 2 cores"
	$(TEST_ENV) $(BIN)/python -m pytest -q -m "not slow" --durations=5

# the documentation site, warnings as errors (tests/test_docs.py builds it too)
docs: $(STAMP)
	$(BIN)/python -m sphinx -W --keep-going -q -b html docs build/docs/html
	@echo "open build/docs/html/index.html"

bench: fmus
	for script in bench/bench_*.py; do $(BIN)/python $$script || exit 1; done

clean:
	rm -rf $(VENV) results build/fmus build/fmus3 build/systems build/docs docs/_generated
