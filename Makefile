# Two commands on a fresh machine:
#   make demo   - create .venv if absent, install everything, run the demo
#   make test   - same install, then the test suite
# The install is skipped when nothing it depends on changed (stamp files keyed on content).

# The ROS 2 Jazzy wheels are CPython 3.11 builds: prefer python3.11 when it is on the PATH.
PYTHON ?= $(shell command -v python3.11 2>/dev/null || echo python3)
VENV   ?= .venv
PIP    := $(VENV)/bin/python -m pip
DEMO   ?= demo

key = $(shell cat $(1) 2>/dev/null | sha256sum | cut -c1-16)
REQ_KEY  := $(call key,requirements.txt requirements-test.txt)
MSGS_KEY := $(call key,$(sort $(shell find msg_defs -type f -not -path '*/__pycache__/*' -not -path '*/build/*')))
PKG_KEY  := $(call key,setup.py setup.cfg package.xml)

REQ_STAMP  := $(VENV)/.stamp-requirements-$(REQ_KEY)
MSGS_STAMP := $(VENV)/.stamp-msgs-$(MSGS_KEY)-$(REQ_KEY)
PKG_STAMP  := $(VENV)/.stamp-package-$(PKG_KEY)-$(REQ_KEY)

.PHONY: install demo test clean-venv

install: $(MSGS_STAMP) $(PKG_STAMP)

demo: install
	$(VENV)/bin/explainable-nav $(DEMO)

# Two workers (pytest-xdist), one per core; each claims its own ROS domain (test/conftest.py).
test: install
	$(VENV)/bin/python -m pytest -q -n 2 --dist loadfile test

$(VENV)/bin/python:
	$(PYTHON) -m venv $(VENV)
	$(PIP) install --upgrade pip

$(REQ_STAMP): | $(VENV)/bin/python
	$(PIP) install -r requirements.txt -r requirements-test.txt
	rm -f $(VENV)/.stamp-requirements-* && touch $@

$(MSGS_STAMP): $(REQ_STAMP)
	$(PIP) install ./msg_defs
	rm -f $(VENV)/.stamp-msgs-* && touch $@

$(PKG_STAMP): $(REQ_STAMP)
	$(PIP) install -e .
	rm -f $(VENV)/.stamp-package-* && touch $@

clean-venv:
	rm -rf $(VENV)
