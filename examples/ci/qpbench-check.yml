# A GitHub Actions workflow that gates your solver with qpbench: copy it to
# .github/workflows/qpbench-check.yml of your project and set SOLVER to your `module:callable`.
#
# The first run has no baseline: commit one made on the same kind of runner with
#   qpbench baseline save qpbench-baseline.json --solver "$SOLVER" --chapter 4
# (it is refused, exit 1, while your solver has answers that are not correct).
# Exit status of `qpbench check`: 0 pass, 1 a regression, 2 bad input (nothing checked).
name: qpbench check

on: [push, pull_request]

env:
  SOLVER: my_package.solver:MySolver

jobs:
  check:
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Install qpbench and your solver
        run: |
          python -m pip install qpbench
          python -m pip install -e .
      - name: Certify every answer and gate the speed against the baseline
        run: >
          qpbench check --solver "$SOLVER" --chapter 4 --no-progress
          --baseline qpbench-baseline.json
          --junit qpbench-check.xml --json qpbench-check.json
      - name: Keep the verdicts
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: qpbench-verdicts
          path: qpbench-check.*
