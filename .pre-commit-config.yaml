# pre-commit hooks (https://pre-commit.com): `pre-commit install` once; they run the venv's pinned tools
# (installed by `make setup`, versions in pyproject.toml [project.optional-dependencies] lint), so the hooks
# and `make lint` / CI agree and need no download.
repos:
  - repo: local
    hooks:
      - id: ruff-check
        name: ruff check
        entry: .venv/bin/ruff check --force-exclude
        language: system
        types: [python]
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check --force-exclude
        language: system
        types: [python]
      - id: mypy-strict-cores
        name: mypy --strict (pure cores, the Makefile's MYPY_STRICT)
        entry: make -s mypy-strict
        language: system
        pass_filenames: false
        files: ^vs_.*\.py$
      - id: layering
        name: lint-imports (layering contracts)
        entry: .venv/bin/lint-imports
        language: system
        pass_filenames: false
        files: ^(vs_.*\.py|pyproject\.toml)$
