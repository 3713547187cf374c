# Two commands do everything on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV ?= .venv
# GPU users: make demo TORCH_SPEC="torch==2.13.0 --index-url https://download.pytorch.org/whl/cu128"
TORCH_SPEC ?= torch==2.13.0
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: setup demo test lint bench clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $(TORCH_SPEC)
	$(BIN)/python -m pip install --quiet -e ".[dev]"
	touch $(STAMP)

setup: $(STAMP)

demo: $(STAMP)
	WANDB_MODE=$${WANDB_MODE:-offline} $(BIN)/dvo demo

test: $(STAMP)
	WANDB_MODE=disabled $(BIN)/python -m pytest -q
	$(BIN)/ruff check .
	$(BIN)/mypy dvo study/scripts

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/mypy dvo study/scripts

bench: $(STAMP)
	WANDB_MODE=disabled $(BIN)/python -m benchmarks

clean:
	rm -rf $(VENV) runs .pytest_cache
