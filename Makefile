# Two entry points: `make run` (default suite, then its report) and `make test`.
# Both create or reuse a local virtual environment in .venv and install qpbench into it, with
# the exact versions the tests pass with (requirements/constraints.txt, written by `make lock`).
PYTHON ?= python3.11
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= results/default
REPORT ?= results/report
STUDIES ?= results/studies
LOCK := requirements/constraints.txt
LATEST ?= .venv-latest

MM_OUT ?= results/mm
#: The reference solvers and the book's generic networks of `make mm`.
MM_SOLVERS ?= daqp proxqp osqp clarabel rnn-generic rnn-generic-anderson rnn-lvi rnn-lvi-anderson

.PHONY: run test test-latest lock studies mm clean

define need_python
	@command -v $(PYTHON) >/dev/null || { echo "error: $(PYTHON) not found (Python >= 3.11 needed; set PYTHON=...)"; exit 1; }
endef

$(BIN)/.installed: pyproject.toml $(LOCK)
	$(need_python)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet -c $(LOCK) -e ".[test]"
	@touch $@

# The experiments write their artefacts into $(OUT); the report reads them (and runs nothing).
run: $(BIN)/.installed
	$(BIN)/qpbench run --suite default --out $(OUT)
	$(BIN)/qpbench verify-rnn --out $(OUT)
	$(BIN)/qpbench claims --out $(OUT)
	$(BIN)/qpbench errata --demo all --fast --out $(OUT)
	$(BIN)/qpbench gallery --out $(OUT)
	$(BIN)/qpbench report $(OUT) --out $(REPORT)

# The shipped studies (studies/*.toml) on a local Dask cluster, then the report with them.
studies: $(BIN)/.installed
	for study in studies/*.toml; do $(BIN)/qpbench sweep $$study --out $(STUDIES) || exit 1; done
	$(BIN)/qpbench report $$(ls -d $(OUT) 2>/dev/null) $(STUDIES) --out $(REPORT)

# The book's networks and reference solvers on a Maros-Meszaros dense subset (not part of `make
# run`: minutes to hours): QPBENCH_MM_DIR is a directory of its .mat files, or qpbenchmark's
# maros_meszaros_dense.py test set. The report's section "Networks on standard problems" shows it.
mm: $(BIN)/.installed
	@test -n "$(QPBENCH_MM_DIR)" || { echo "error: set QPBENCH_MM_DIR to a directory of Maros-Meszaros .mat files or a qpbenchmark test set FILE.py"; exit 2; }
	$(BIN)/qpbench run --suite $(QPBENCH_MM_DIR) $(foreach s,$(MM_SOLVERS),--solver $(s)) --profile low --profile mid --repeats 1 --out $(MM_OUT)
	$(BIN)/qpbench report $(MM_OUT) --out $(MM_OUT)/report

test: $(BIN)/.installed
	$(BIN)/python -m pytest -q -n 2

# The tests on the newest versions that pyproject.toml allows, in a venv of their own.
test-latest:
	$(need_python)
	rm -rf $(LATEST)
	$(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/python -m pip install --quiet --upgrade pip
	$(LATEST)/bin/python -m pip install --quiet --upgrade -e ".[test]"
	$(LATEST)/bin/python -m pip freeze --exclude-editable
	$(LATEST)/bin/python -m pytest -q -n 2

# Refresh the lock: the newest allowed versions, resolved in a scratch venv (then run `make test`).
lock:
	$(need_python)
	rm -rf .venv-lock
	$(PYTHON) -m venv .venv-lock
	.venv-lock/bin/python -m pip install --quiet --upgrade pip
	.venv-lock/bin/python -m pip install --quiet -e ".[test]"
	{ echo "# The exact versions the tests pass with (Python 3.11, Linux x86-64), installed by \`make run\` and \`make test\`"; \
	  echo "# as pip constraints. Written by \`make lock\` (newest versions the bounds in pyproject.toml allow); do not edit."; \
	  .venv-lock/bin/python -m pip freeze --all --exclude-editable | grep -v "^pip==" | sort -f; } > $(LOCK)
	rm -rf .venv-lock

clean:
	rm -rf $(VENV) $(LATEST) .venv-lock results .pytest_cache
