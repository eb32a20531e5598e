# Two entry points: `make mission` (set up + run the default scenario) and `make test`.
VENV    ?= .venv
PY      := $(VENV)/bin/python
SCENARIO ?= aft_tether_damped
# No DDS traffic may leave loopback; tests pick their own ROS_DOMAIN_ID.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

.PHONY: setup mission test bench clean

$(VENV)/.installed: pyproject.toml
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -e '.[test]'
	touch $@

setup: $(VENV)/.installed

mission: $(VENV)/.installed
	mkdir -p bags
	$(VENV)/bin/oedipus-mission $(SCENARIO)
	$(VENV)/bin/oedipus-sim run $(SCENARIO) --csv bags/$(SCENARIO).csv --summary bags/$(SCENARIO).summary.json

test: $(VENV)/.installed
	$(PY) -m pytest -q

bench: $(VENV)/.installed
	$(PY) benchmarks/bench_core.py
	$(PY) benchmarks/bench_graph.py

clean:
	rm -rf $(VENV) build *.egg-info
