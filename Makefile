# Two entry points: `make mission` (set up + run the default scenario) and `make test`.
VENV    ?= .venv
PY      := $(VENV)/bin/python
SCENARIO ?= aft_tether_damped
# No DDS traffic may leave loopback; tests pick their own ROS_DOMAIN_ID.
export ROS_AUTOMATIC_DISCOVERY_RANGE := LOCALHOST

# The exact tested versions (constraints.txt) within pyproject's ranges; the test extra pulls the
# optional features (dask, parquet) so their tests run too.
EXTRAS  ?= test,dask,parquet,study

.PHONY: setup mission test bench constraints clean

$(VENV)/.installed: pyproject.toml constraints.txt
	python3 -m venv $(VENV)
	$(PY) -m pip install -q --upgrade pip
	$(PY) -m pip install -q -c constraints.txt -e '.[$(EXTRAS)]'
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

# Rewrite constraints.txt from the venv after a dependency change (then run `make test`).
constraints: $(VENV)/.installed
	{ head -n 3 constraints.txt; $(PY) -m pip freeze --exclude-editable | grep -v '^#'; } > constraints.txt.new
	mv constraints.txt.new constraints.txt

clean:
	rm -rf $(VENV) build *.egg-info
