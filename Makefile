# Two commands do everything on a fresh machine with Python >= 3.11 and make:
#   make run   - create .venv if needed, install neurosim, run the main job
#   make test  - create .venv if needed, install neurosim with test extras and the system browser the
#                page tests drive (Debian's chromium, with apt-get when run as root), run the tests
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
RUN_ARGS ?=
CHROMIUM ?= /usr/bin/chromium

.PHONY: run test install install-test browser clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip

$(VENV)/.installed: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e .
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -q -e '.[test]'
	touch $(VENV)/.installed $@

install: $(VENV)/.installed
install-test: $(VENV)/.installed-test

# The live page's tests drive a real headless Chromium: Debian's package, never a browser download.
browser:
	@if [ ! -x "$(CHROMIUM)" ]; then \
	  if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null; then \
	    echo "installing Debian's chromium for the page tests"; \
	    apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; \
	  else \
	    echo "the page tests need $(CHROMIUM): install Debian's chromium package (sudo apt-get install chromium)"; exit 1; \
	  fi; \
	fi

run: $(VENV)/.installed
	$(BIN)/neurosim run scripts/perac_nav.yaml $(RUN_ARGS)

test: $(VENV)/.installed-test browser
	$(BIN)/python -m pytest

clean:
	rm -rf $(VENV) runs
