# make demo   - set up .venv from environment.txt if needed, run the main job on the default patient
# make test   - set up .venv if needed, run the whole test suite (notebooks included)
# make bench  - run the benchmarks in tests/benchmarks/ (ratios against in-process baselines)
# make lab    - set up .venv if needed, start JupyterLab on 127.0.0.1 in notebooks/
# make app    - set up .venv if needed, start the design app (Voila, notebooks/app.ipynb) on 127.0.0.1
PY ?= python3
VENV := .venv
STAMP := $(VENV)/.installed

LAB_PORT ?= 8888
APP_PORT ?= 8866

.PHONY: demo test bench lab app kernels clean-venv

$(STAMP): environment.txt pyproject.toml
	test -x $(VENV)/bin/python || $(PY) -m venv $(VENV)
	$(VENV)/bin/python -m pip install -q --upgrade pip
	$(VENV)/bin/python -m pip install -q -r environment.txt
	$(VENV)/bin/python -m pip install -q --no-deps -e .
	touch $(STAMP)

demo: $(STAMP)
	$(VENV)/bin/designtool demo

# two test processes (pytest-xdist), a test file per process: the CI machine has 2 cores; the files go
# longest first (tests/conftest.py, tests/durations.json; DESIGNTOOL_TEST_DURATIONS=tests/durations.json
# make test measures the table again)
TEST_JOBS ?= 2

test: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/python -m pytest -n $(TEST_JOBS) --dist loadfile designtool tests

bench: $(STAMP)
	MPLBACKEND=Agg $(VENV)/bin/python -m pytest -q -s -p no:cacheprovider tests/benchmarks --override-ini addopts=

# as root (a container), JupyterLab refuses to start without --allow-root
ALLOW_ROOT := $(if $(filter 0,$(shell id -u 2>/dev/null)),--allow-root,)
lab: $(STAMP)
	cd notebooks && ../$(VENV)/bin/jupyter lab --ServerApp.ip=127.0.0.1 --ServerApp.port=$(LAB_PORT) --ServerApp.root_dir=. $(ALLOW_ROOT)

# JUPYTER_PATH finds notebooks/voila/templates/designtool: Voila's lab template without its CDN links;
# JUPYTER_CONFIG_PATH finds notebooks/voila/voila.py: kernels shut down on page unload, orphans culled
app: $(STAMP)
	JUPYTER_PATH=$(CURDIR)/notebooks JUPYTER_CONFIG_PATH=$(CURDIR)/notebooks/voila $(VENV)/bin/voila notebooks/app.ipynb --template=designtool \
	  --Voila.ip=127.0.0.1 --port=$(APP_PORT)

kernels: $(STAMP)
	$(VENV)/bin/designtool kernels

clean-venv:
	rm -rf $(VENV)
