# space_docking: the two commands of the README.
#   make demo   set up .venv if needed, run the docking study over DDS
#   make test   set up .venv if needed, run the test suite
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
STAMP  := $(VENV)/.installed
OUT    ?= demo_out

# DDS stays on this machine: no discovery traffic leaves loopback.
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
# No fixed ROS_DOMAIN_ID: each launch takes a domain of its own (space_docking.domains);
# `make demo ROS_DOMAIN_ID=42` gives one.
export MPLBACKEND ?= Agg

.PHONY: all demo test venv clean

all: test

# The venv is (re)built when it is missing or older than the package metadata.
$(STAMP): setup.py setup.cfg package.xml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[ros,test]"
	@touch $(STAMP)

venv: $(STAMP)

test: $(STAMP)
	$(VENV)/bin/pytest

demo: $(STAMP)
	$(VENV)/bin/space-docking demo --out $(OUT)

clean:
	rm -rf $(VENV) build install log .pytest_cache
