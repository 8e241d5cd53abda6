# Two commands for a new user: `make demo` and `make test`.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
RLLIB_DEPS := dm-tree lz4 "ormsgpack>=1.7.0" pandas "pyarrow>=23.0.0" "tensorboardX>=1.9" fsspec "pydantic>=2.5,<3" scipy
TORCH  ?= torch==2.13.0

.PHONY: install demo test lint format bench docs clean

$(STAMP): pyproject.toml
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip
	# The pinned CPU build first: a bare `torch` requirement would pull a CUDA build.
	# [ray] too, so that `make test` runs the Ray backend's tests (they skip without it).
	$(BIN)/python -m pip install --quiet "$(TORCH)"
	$(BIN)/python -m pip install --quiet -e ".[all,test,ray]"
	# RLlib's own dependencies, so that tests/test_rllib.py runs: RLlib ships inside ray, and
	# its extra pins an older Gymnasium than the one the package is tested under (the `rllib`
	# extra of pyproject.toml installs RLlib as its authors pin it).
	$(BIN)/python -m pip install --quiet $(RLLIB_DEPS)
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	$(BIN)/startcurriculum train --task maze-discrete --curriculum sg --performance pmm \
		--iterations 200 --seed 0 --out runs/demo --overwrite
	$(BIN)/startcurriculum maps runs/demo
	$(BIN)/startcurriculum report runs/demo --out runs/demo/report

test: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/mypy
	# one worker per core; a file's tests stay on one worker, so its module-scoped fixtures
	# (a Ray cluster, cached key starts, a trained policy) are built once
	$(BIN)/python -m pytest -n auto --dist loadfile

# mypy reads its settings (the files, the per-module exceptions) from pyproject.toml.
lint: $(STAMP)
	$(BIN)/ruff check src tests benchmarks examples
	$(BIN)/ruff format --check src tests benchmarks examples
	$(BIN)/mypy

format: $(STAMP)
	$(BIN)/ruff format src tests benchmarks examples
	$(BIN)/ruff check --fix src tests benchmarks examples

bench: $(STAMP)
	$(BIN)/startcurriculum bench

# The documentation site, API reference included, into build/site (strict: any warning fails).
docs: $(STAMP)
	$(BIN)/mkdocs build --strict --site-dir build/site

clean:
	rm -rf $(VENV) build dist src/*.egg-info .pytest_cache .ruff_cache .mypy_cache
