# Entry points documented in README.md.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: install demo test test-fast bench reproduce lint check clean

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test,sdpa]'
	touch $(STAMP)

install: $(STAMP)

# The verdict's exit code is make's: 0 only when the demo design is certified.
demo: $(STAMP)
	$(BIN)/lmifb-verify examples/quanser_suspension_position.json --out lmifb-out/quanser_suspension_position; \
	  code=$$?; echo "exit code $$code -- report: lmifb-out/quanser_suspension_position/report.html"; \
	  exit $$code

test: $(STAMP)
	$(BIN)/python -m pytest -q

test-fast: $(STAMP)
	$(BIN)/python -m pytest -q -m "not slow"

bench: $(STAMP)
	$(BIN)/pip install --quiet -e '.[test,bench,sdpa]'
	rm -f benchmarks/results/*.json
	$(BIN)/python -m pytest benchmarks -q --benchmark-only --benchmark-json=benchmarks/results/pytest-benchmark.json
	$(BIN)/python benchmarks/make_report.py

reproduce: $(STAMP)
	$(BIN)/python -m lmifb.reproduce --out docs/figures

lint: $(STAMP)
	$(BIN)/ruff check lmifb proofs_check reports tests

# Lint and types; CI (.ci/run) runs this before `make test`.
check: lint
	$(BIN)/mypy lmifb proofs_check reports

clean:
	rm -rf lmifb-out build *.egg-info
