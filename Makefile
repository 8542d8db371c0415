# strongarm: `make demo` plans the paper's task T1 on the built-in RR arm; `make test` runs
# the tests. Both set everything up first (a virtualenv in .venv with every dependency).
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed

.PHONY: setup demo test lint bench docs

setup: $(STAMP)

$(STAMP): pyproject.toml scripts/setup.sh
	bash scripts/setup.sh $(VENV)
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/strongarm solve --task T1 --splines 6 --limits 50% 75% --starts 100 --seed 0 \
		--samples 2001 --out t1.json --plot t1.png

test: $(STAMP)
	$(PY) -m pytest -n auto --dist loadfile

lint: $(STAMP)
	$(VENV)/bin/ruff check src tests benchmarks

bench: $(STAMP)
	$(PY) benchmarks/bench_solvers.py

docs: $(STAMP)  # the manual (MkDocs, no network needed) in site/: open site/index.html
	$(PY) -m mkdocs build --strict
