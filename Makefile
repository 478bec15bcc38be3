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

.PHONY: all demo test venv clean netns-tools

all: test

# The venv is (re)built when it is missing or older than the package metadata.
$(STAMP): setup.py setup.cfg package.xml space_docking/models/native.cpp
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -e ".[ros,test,native]"
	@$(VENV)/bin/space-docking native build || \
	  echo "note: the URDF plants use their Python step (slower, same results to round-off)"
	@touch $(STAMP)

venv: $(STAMP)

# The network-namespace tests (test_transport_netns.py, test_link_netns.py) need root,
# iproute2 (ip, tc) and nft (packet loss). As root with apt-get, install what is missing,
# best effort: without them those tests skip and say why.
netns-tools:
	@if [ "$$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1 && \
	   { ! command -v nft >/dev/null 2>&1 || ! command -v tc >/dev/null 2>&1; }; then \
	  echo "installing nftables and iproute2 for the network-namespace tests"; \
	  { apt-get install -y -qq nftables iproute2 || \
	    { apt-get update -qq && apt-get install -y -qq nftables iproute2; }; } >/dev/null 2>&1 || \
	  echo "note: could not install nftables/iproute2: the packet-loss tests will skip"; \
	fi

test: $(STAMP) netns-tools
	$(VENV)/bin/pytest

demo: $(STAMP)
	$(VENV)/bin/space-docking demo --out $(OUT)

clean:
	rm -rf $(VENV) build install log .pytest_cache
