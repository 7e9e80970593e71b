# Two entry points: `make run` (default suite, then its report) and `make test`.
# Both create or reuse a local virtual environment in .venv and install qpbench into it.
PYTHON ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= results/default
REPORT ?= results/report
STUDIES ?= results/studies

.PHONY: run test studies clean

$(BIN)/.installed: pyproject.toml
	@command -v $(PYTHON) >/dev/null || { echo "error: $(PYTHON) not found (Python >= 3.11 needed; set PYTHON=...)"; exit 1; }
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -e ".[test]"
	@touch $@

# The experiments write their artefacts into $(OUT); the report reads them (and runs nothing).
run: $(BIN)/.installed
	$(BIN)/qpbench run --suite default --out $(OUT)
	$(BIN)/qpbench verify-rnn --out $(OUT)
	$(BIN)/qpbench claims --out $(OUT)
	$(BIN)/qpbench errata --demo all --fast --out $(OUT)
	$(BIN)/qpbench report $(OUT) --out $(REPORT)

# The shipped studies (studies/*.toml) on a local Dask cluster, then the report with them.
studies: $(BIN)/.installed
	for study in studies/*.toml; do $(BIN)/qpbench sweep $$study --out $(STUDIES) || exit 1; done
	$(BIN)/qpbench report $$(ls -d $(OUT) 2>/dev/null) $(STUDIES) --out $(REPORT)

test: $(BIN)/.installed
	$(BIN)/python -m pytest -q -n 2

clean:
	rm -rf $(VENV) results .pytest_cache
