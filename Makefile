# hev-gym — the two quick-start commands: `make demo` and `make test`.
# Both create .venv and install everything from the package registries.

PYTHON ?= python3
VENV := .venv
PY := $(VENV)/bin/python
PIP := $(VENV)/bin/pip
STAMP := $(VENV)/.installed
FIGURES ?= figures

.PHONY: demo test install bench lint clean check-readme

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip
	$(PIP) install torch==2.13.0
	$(PIP) install -e ".[rl,cycles,test]"
	touch $(STAMP)

install: $(STAMP)

demo: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/hev-gym demo --plots $(FIGURES)

test: $(STAMP)
	MPLBACKEND=Agg $(PY) -m pytest tests

bench: $(STAMP)
	$(VENV)/bin/hev-gym bench

# the newcomer test: every command of the README's bash blocks, small budgets (tests/readme_check.py)
check-readme: $(STAMP)
	MPLBACKEND=Agg $(PY) tests/readme_check.py

lint: $(STAMP)
	$(VENV)/bin/ruff check hev_gym agents tests benchmarks

clean:
	rm -rf $(VENV) $(FIGURES) .pytest_cache
