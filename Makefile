# The two README commands. Both run scripts/bootstrap.sh first (creates/reuses .venv).
.PHONY: demo test lint bootstrap clean

PY := .venv/bin/python

bootstrap:
	@scripts/bootstrap.sh

demo: bootstrap
	@$(PY) -m track_twin.cli demo

# the suite on TEST_WORKERS pytest-xdist workers (one test file per worker at a time), then the
# serial-marked tests (they measure the suite's own latency and memory) alone; exit 5 (nothing
# selected, e.g. PYTEST_ARGS names one file) counts as passed. TEST_WORKERS=0: all in one process
TEST_WORKERS ?= 2

test: bootstrap
	@$(PY) -m ruff check .
	@rc=0; \
	$(PY) -m pytest -n $(TEST_WORKERS) --dist loadfile -m "not serial" $(PYTEST_ARGS) || rc=$$?; [ $$rc -ne 5 ] || rc=0; \
	$(PY) -m pytest -m serial $(PYTEST_ARGS) || { r=$$?; [ $$r -eq 5 ] || rc=$$r; }; \
	exit $$rc

lint: bootstrap
	@$(PY) -m ruff check .

clean:
	rm -rf build runs .pytest_cache
