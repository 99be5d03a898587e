# Two targets do all the set-up they need on a fresh machine with Python 3.11 and make:
#   make study   -- build .venv from environment.lock (if missing or older), run the default study
#   make test    -- the same environment, then pytest (the Snakemake lint checks among its
#                   tests) and ruff
# `make lock` regenerates environment.lock (needs the package index; see README).

PYTHON ?= $(shell command -v python3.11 || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-from-lock
JOBS   ?= 2
REPORT := results/report/index.html

.PHONY: study test lint env lock clean-results

env: $(STAMP)

# The venv is rebuilt whenever environment.lock (or the package metadata) is newer than it.
# Byte-compiled once here, the package included, on every core (pip compiles on one; an
# edited module's stale .pyc is ignored by its mtime): these machines set
# PYTHONDONTWRITEBYTECODE=1, so Python never writes a .pyc itself, and every job process would
# compile each module it imports again (without the .pyc files, importing ipmc.stages.fidelity
# took 2.4 s CPU instead of 0.8 s). Files that do not compile (test data of some packages) are
# left as pip leaves them.
$(STAMP): environment.lock pyproject.toml
	rm -rf $(VENV)
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile --require-hashes -r environment.lock
	$(BIN)/python -m pip install --quiet --disable-pip-version-check --no-compile --no-deps --no-build-isolation -e .
	$(BIN)/python -c "import compileall, sysconfig; [compileall.compile_dir(d, quiet=2, workers=0) for d in (sysconfig.get_paths()['purelib'], 'ipmc')]"
	touch $(STAMP)

study: $(STAMP)
	$(BIN)/snakemake -j$(JOBS) --profile workflow/profiles/default
	@echo "HTML report: $(abspath $(REPORT))"

# snakefmt --check and snakemake --lint run inside pytest (tests/workflow/test_lint.py), so the
# test target adds only ruff; `make lint` runs all four on their own.
test: $(STAMP)
	$(BIN)/python -m pytest
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

lint: $(STAMP)
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/snakefmt --check Snakefile workflow/rules
	$(BIN)/python -m tests.workflow.lint_check

# Regenerate the lock: every runtime, test and build dependency, transitive ones included,
# pinned with hashes, for CPython 3.11 on x86_64 Linux (the project's machines).
lock:
	$(PYTHON) -m venv .lock-tools
	.lock-tools/bin/python -m pip install --quiet uv
	.lock-tools/bin/uv pip compile pyproject.toml --extra test --extra build \
	    --generate-hashes --python-version 3.11 --python-platform x86_64-manylinux_2_28 \
	    --no-header --output-file environment.lock
	rm -rf .lock-tools

clean-results:
	find results -mindepth 1 ! -name README.md -exec rm -rf {} +
