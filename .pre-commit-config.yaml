# pre-commit install   (the tools come from the project's environment: make .venv/bin/.installed)
# The same checks run in `make test` (tests/test_code_quality.py, tests/test_architecture.py).
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: ruff check --fix
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format
        entry: ruff format
        language: system
        types: [python]
      - id: import-linter
        name: import-linter (layers)
        entry: lint-imports
        language: system
        pass_filenames: false
        types: [python]
      - id: mypy
        name: mypy (qpbench)
        entry: mypy
        language: system
        pass_filenames: false
        types: [python]
