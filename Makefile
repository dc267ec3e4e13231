# Two commands on a fresh machine:
#   make demo   set up .venv and run the main job on the bundled tea-making study
#   make test   set up .venv (with the test extras) and run the whole test suite
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
OUT ?= out/study

.PHONY: demo test setup setup-test system-deps bench clean

# espeak-ng (speech synthesis, used by the audio tests), sox, the PostgreSQL server
# (the repository's tests start one of their own) and chromium (the web app's browser
# tests) come from Debian's packages; install them when they are missing.
system-deps:
	@if ! command -v espeak-ng >/dev/null 2>&1 || ! command -v sox >/dev/null 2>&1 \
	    || ! ls /usr/lib/postgresql/*/bin/pg_ctl >/dev/null 2>&1 || ! command -v chromium >/dev/null 2>&1; then \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -q && $$SUDO apt-get install -y -q --no-install-recommends espeak-ng sox postgresql chromium; \
	fi

$(VENV)/.installed: pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q --disable-pip-version-check --upgrade pip
	$(PY) -m pip install -q --disable-pip-version-check -e .
	@touch $@

# The tests cover every optional backend (video pose needs the [video] extra).
# Stable-Baselines3 needs PyTorch: install the CPU build that lies on this machine's
# disk first, so pip does not fetch a multi-gigabyte CUDA build.
$(VENV)/.installed-test: $(VENV)/.installed
	$(PY) -m pip install -q --disable-pip-version-check "torch==2.13.0"
	$(PY) -m pip install -q --disable-pip-version-check -e ".[test,sb3,video]"
	@touch $@

setup: $(VENV)/.installed
setup-test: system-deps $(VENV)/.installed-test

demo: setup
	$(VENV)/bin/assistlearn study --out $(OUT)

# On every core: each module's tests in one worker (tests/conftest.py says why).
test: setup-test
	$(PY) -m pytest -n auto --dist loadgroup

bench: setup
	$(PY) benchmarks/bench_trainer.py

clean:
	rm -rf $(VENV) out .pytest_cache
