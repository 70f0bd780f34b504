# RECOVER — the README's commands. Every target runs the setup it needs first; setups are
# idempotent (a stamp in .venv, redone when pyproject.toml changes).
#
#   make run / demo / serve / compile   the core only: SWI-Prolog + fastapi, uvicorn, pydantic,
#                                       rdflib, pyswip (no torch, no sentence-transformers, no
#                                       ai2thor): a venv of ~60 MB, under a minute
#   make lint                           ruff + mypy (configured in pyproject.toml), on the
#                                       full setup; `make test` runs it first
#   make test                           the core + every test dependency (all extras: the LLM
#                                       grounding with torch, AI2-THOR, bench, pytest,
#                                       schemathesis, selenium) + Chromium for the browser test
#   make setup / bench                  the core + all extras
#   make wheel                          dist/recover-*.whl (prolog/ and ontology_ttl/ inside it)
#
# torch: `pip install torch` from PyPI alone pulls the CUDA build (GBs) on Linux. On a laptop
# set RECOVER_TORCH_INDEX to PyTorch's CPU wheel index (see docs/README-ux.md); unset, torch
# comes from the default index (where the CPU wheel lies on the project's machines).
SHELL := /bin/bash
VENV  ?= .venv
PY    := $(VENV)/bin/python
PIP   := $(VENV)/bin/pip
CORE  := $(VENV)/.recover-core
FULL  := $(VENV)/.recover-full
BROWSER := $(VENV)/.recover-browser
POSTGRES := $(VENV)/.recover-postgres
NGINX := $(VENV)/.recover-nginx
export HF_HUB_OFFLINE := 1
export TRANSFORMERS_OFFLINE := 1
export LITELLM_LOCAL_MODEL_COST_MAP := True

.PHONY: setup setup-core setup-browser run demo serve test test-heavy test-prolog bench compile contract clean wheel
.PHONY: setup-postgres lint
.PHONY: setup-nginx

setup: $(FULL)
setup-core: $(CORE)
setup-browser: $(BROWSER)
setup-postgres: $(POSTGRES)
setup-nginx: $(NGINX)

# SWI-Prolog from the OS packages (Debian 12: 9.0.4 -> pyswip; Debian 13: 9.2.9 -> janus-swi),
# then a venv with the package and its core dependencies only.
$(CORE): pyproject.toml
	@echo ">> setup (core): SWI-Prolog, a venv in $(VENV), the recover package with fastapi, uvicorn, pydantic, rdflib, pyswip (~60 MB, under a minute)"
	@command -v swipl >/dev/null 2>&1 || { \
	  echo ">> installing SWI-Prolog from the OS packages (swi-prolog-nox, about a minute)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] && echo "" || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq swi-prolog-nox; }
	@swipl --version
	@[ -x $(PY) ] || python3 -m venv $(VENV)
	@$(PIP) install -q --upgrade pip
	@$(PIP) install -q -e .
	@$(PY) -c 'from recover.bridge import swipl_version as v, JANUS_MIN_VERSION as m; import sys; sys.exit(0 if (v() or (0,)) >= m else 1)' \
	  && { $(PIP) install -q 'janus-swi==1.5.3' && echo ">> janus-swi installed" || echo ">> janus-swi did not build; the bridge uses pyswip"; } \
	  || echo ">> SWI-Prolog < 9.1.12: the bridge uses pyswip"
	@echo ">> core ready: $$(du -sm $(VENV) | cut -f1) MB in $(VENV)"
	@touch $(CORE)

# Everything: torch pinned to the CPU build (from RECOVER_TORCH_INDEX when set), then the
# extras: llm (litellm, sentence-transformers), thor (ai2thor), bench (owlready2, matplotlib),
# test (pytest, schemathesis, hypothesis, selenium).
$(FULL): $(CORE)
	@echo ">> setup (all extras): torch (CPU) $${RECOVER_TORCH_INDEX:+from $$RECOVER_TORCH_INDEX }, litellm, sentence-transformers, ai2thor, owlready2, matplotlib, pytest, schemathesis, selenium (~2 GB, a few minutes)"
	@$(PIP) install -q torch==2.13.0 $${RECOVER_TORCH_INDEX:+--index-url "$$RECOVER_TORCH_INDEX"}
	@$(PIP) install -q -e '.[llm,thor,bench,test]'
	@echo ">> all extras ready: $$(du -sm $(VENV) | cut -f1) MB in $(VENV)"
	@touch $(FULL)

# Headless Chromium and its driver for the browser test (tests/api/test_ui_browser.py).
$(BROWSER): $(CORE)
	@if command -v chromium >/dev/null 2>&1 && command -v chromedriver >/dev/null 2>&1; then :; \
	elif command -v apt-get >/dev/null 2>&1; then \
	  echo ">> installing Chromium and chromedriver from the OS packages for the browser test (about a minute)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] && echo "" || echo sudo ); \
	  { $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq chromium chromium-driver; } \
	    || echo ">> could not install Chromium: the browser test will be skipped"; \
	else echo ">> no apt-get: install chromium and chromedriver yourself, or the browser test is skipped"; fi
	@touch $(BROWSER)

# PostgreSQL's server binaries for the store suite on PostgreSQL (tests/store): the tests
# start a throw-away server from them (tests/pg_support.py); no service is configured.
$(POSTGRES): $(CORE)
	@if ls /usr/lib/postgresql/*/bin/pg_ctl >/dev/null 2>&1 || command -v pg_ctl >/dev/null 2>&1; then :; \
	elif command -v apt-get >/dev/null 2>&1; then \
	  echo ">> installing PostgreSQL from the OS packages for the PostgreSQL store tests (about a minute)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] && echo "" || echo sudo ); \
	  { $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq postgresql; } \
	    || echo ">> could not install PostgreSQL: the PostgreSQL store tests will be skipped"; \
	else echo ">> no apt-get: install PostgreSQL yourself, or the PostgreSQL store tests are skipped"; fi
	@touch $(POSTGRES)

# nginx for the replicated topology's test (tests/scale/test_replicas.py runs docker/nginx.conf
# in front of two `recover serve` on loopback ports); no service is configured.
$(NGINX): $(CORE)
	@if command -v nginx >/dev/null 2>&1 || [ -x /usr/sbin/nginx ]; then :; \
	elif command -v apt-get >/dev/null 2>&1; then \
	  echo ">> installing nginx from the OS packages for the replicas test (about a minute)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] && echo "" || echo sudo ); \
	  { $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq nginx; } \
	    || echo ">> could not install nginx: the nginx replicas test will be skipped"; \
	else echo ">> no apt-get: install nginx yourself, or the nginx replicas test is skipped"; fi
	@touch $(NGINX)

compile: setup-core
	$(VENV)/bin/recover compile

run: setup-core
	$(VENV)/bin/recover run T2 --inject DroppingAndBreakingObjFailure

demo: setup-core
	$(VENV)/bin/recover run T4 --inject EnclosedObjectFailure
	$(VENV)/bin/recover run T7 --inject DroppingAndBreakingObjFailure
	$(VENV)/bin/recover run T10 --inject DietaryConstraintsViolationFailure

serve: setup-core
	$(VENV)/bin/recover serve

test-prolog: setup-core compile
	swipl -g run_all -t halt tests/prolog/run_all.pl

# ruff (rules in pyproject.toml's [tool.ruff]) on every Python tree; mypy on the two shipped
# packages (files and strictness in [tool.mypy]). Both come with the test extra.
lint: setup
	$(VENV)/bin/ruff check service clients tests bench
	$(VENV)/bin/mypy

# lint first: a finding stops the run before the (minutes long) suite starts.
test: setup setup-browser compile lint
	$(PY) -m pytest -q -m 'not heavy'

test-heavy: setup setup-browser compile
	$(PY) -m pytest -q -m heavy

# The store suite runs on PostgreSQL too: its server binaries come with the test setup.
test test-heavy: setup-postgres
# The replicated topology's test runs the real nginx.
test test-heavy: setup-nginx

bench: setup
	$(VENV)/bin/recover bench --json bench/results/symbolic.json --plot bench/results/symbolic.png
	$(PY) bench/kb_bench.py
	$(PY) bench/recovery_bench.py --tasks T12
	$(PY) bench/detection_bench.py
	$(PY) bench/kitchen_bench.py

# A wheel of both packages (recover, recover_client) with the Prolog and the Turtle inside
# (setup.py's build hook copies them into recover/_data); needs only a pip, so no setup runs:
# the project venv's when there is one, else python3's.
WHEEL_PY := $(if $(wildcard $(PY)),$(PY),python3)
wheel:
	$(WHEEL_PY) -m pip wheel . --no-deps -w dist
	@ls -1 dist/recover-*.whl

clean:
	rm -rf $(VENV) *.egg-info .pytest_cache .mypy_cache .ruff_cache
