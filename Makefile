# hev-gym — the two quick-start commands: `make demo` and `make test`.
# Both create .venv and install everything from the package registries.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.installed
FIGURES ?= figures

.PHONY: demo test test-browser test-latest install bench lint clean check-readme gallery

# constraints.txt pins every package to the versions make test last passed with, so a
# fresh machine installs what CI tested; make test-latest installs unpinned instead.
$(STAMP): pyproject.toml constraints.txt
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip
	$(PIP) install -c constraints.txt torch==2.13.0
	$(PIP) install -c constraints.txt -e ".[rl,cycles,test]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/hev-gym demo --plots $(FIGURES)

test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest tests

# the report in headless Chromium (part of make test too); needs Debian's chromium package
# (apt-get install -y chromium; .ci/run installs it)
test-browser: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest tests/report/test_browser.py

# the frames, GIF and report screenshot of README's gallery (docs/gallery/)
gallery: $(STAMP)
	MPLBACKEND=Agg $(PY) docs/make_gallery.py

# for whoever upgrades: the newest releases the version ranges of pyproject.toml allow, in
# a separate venv; if it passes, regenerate constraints.txt from it (see its header)
LATEST := .venv-latest
test-latest:
	$(PYTHON) -m venv $(LATEST)
	$(LATEST)/bin/pip install --upgrade pip
	$(LATEST)/bin/pip install torch==2.13.0
	$(LATEST)/bin/pip install --upgrade -e ".[rl,cycles,test]"
	MPLBACKEND=Agg $(LATEST)/bin/python -m pytest tests

bench: $(STAMP)
	$(VENV)/bin/hev-gym bench

# the newcomer test: every command of the README's bash blocks, small budgets (tests/readme_check.py)
check-readme: $(STAMP)
	MPLBACKEND=Agg $(PY) tests/readme_check.py

lint: $(STAMP)
	$(VENV)/bin/ruff check hev_gym agents tests benchmarks

clean:
	rm -rf $(VENV) $(LATEST) $(FIGURES) .pytest_cache
