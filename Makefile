# Both targets create their own virtual environment, so a fresh clone needs nothing but Python 3.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin

.PHONY: demo test lint bench clean

$(BIN)/activate:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip

$(VENV)/.installed: $(BIN)/activate pyproject.toml
	$(BIN)/pip install --quiet -e '.[test]'
	touch $@

demo: $(VENV)/.installed
	$(BIN)/laminate build designs/manipulator_3dof.yaml -o out/manipulator_3dof
	$(BIN)/laminate simulate designs/manipulator_3dof.yaml --task circle -o out/manipulator_3dof_simulation

# Cheapest first: the import contracts of pyproject.toml (the layers), the linters, then the tests.
test: lint
	$(BIN)/python -m pytest

# lint-imports, ruff (rules in pyproject.toml; `ruff check` only, the code keeps its hand layout)
# and mypy (the packages, bench scripts and tests), each with zero findings.
lint: $(VENV)/.installed
	$(BIN)/lint-imports
	$(BIN)/ruff check .
	$(BIN)/mypy

bench: $(VENV)/.installed
	for f in bench/*.py; do $(BIN)/python $$f || exit 1; done

clean:
	rm -rf $(VENV) out
