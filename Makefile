# The two README commands. Both run scripts/bootstrap.sh first (creates/reuses .venv).
.PHONY: demo test lint bootstrap clean

PY := .venv/bin/python

bootstrap:
	@scripts/bootstrap.sh

demo: bootstrap
	@$(PY) -m track_twin.cli demo

test: bootstrap
	@$(PY) -m ruff check .
	@$(PY) -m pytest $(PYTEST_ARGS)

lint: bootstrap
	@$(PY) -m ruff check .

clean:
	rm -rf build runs .pytest_cache
