# igtbench: set-up, tests and experiments. `make test` and `make reproduce-paper`
# create .venv on first use.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: venv test bench evaluate clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	$(BIN)/python -m pytest

bench: $(STAMP)
	$(BIN)/python benchmarks/bench_distance.py
	$(BIN)/python benchmarks/bench_controllers.py

# Both controllers (paper parameters) on 60 fresh movements; resumes an interrupted run and
# only rebuilds the report of a finished one.
EVAL_DIR ?= results/evaluation
evaluate: $(STAMP)
	@if [ -f $(EVAL_DIR)/manifest.json ]; then $(BIN)/igtbench report $(EVAL_DIR); \
	else $(BIN)/igtbench evaluate --out $(EVAL_DIR); fi

clean:
	rm -rf $(VENV) build *.egg-info
