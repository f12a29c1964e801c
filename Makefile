# organoid: developer entry points.  `make demo` and `make test` are all a newcomer needs.
#
#   make demo    create .venv (if missing), install the package, run configs/demo.yaml
#   make test    install the test extra into .venv, run the test suite
#   make bench   time the compiled time loop (steps/s per cell number)
#   make clean   remove caches, build files and the demo output; distclean also removes .venv
#
# Installs happen only when pyproject.toml is newer than the stamp file in .venv.
# Extra pip flags (e.g. an index or --no-build-isolation offline): make PIP_FLAGS=...

PYTHON    ?= python3
VENV      ?= .venv
PIP_FLAGS ?=
VPY       := $(VENV)/bin/python
ORGANOID  := $(VENV)/bin/organoid
STAMP     := $(VENV)/.stamp-install
TESTSTAMP := $(VENV)/.stamp-install-test
DEMO_OUT  := results/demo.h5

.PHONY: demo test bench clean distclean

$(VPY):
	$(PYTHON) -m venv $(VENV)

$(STAMP): pyproject.toml | $(VPY)
	$(VPY) -m pip install $(PIP_FLAGS) -e .
	@touch $@

$(TESTSTAMP): pyproject.toml | $(VPY)
	$(VPY) -m pip install $(PIP_FLAGS) -e '.[test]'
	@touch $@ $(STAMP)

demo: $(STAMP)
	@mkdir -p $(dir $(DEMO_OUT))
	$(ORGANOID) run configs/demo.yaml -o $(DEMO_OUT)
	@echo "demo output: $(abspath $(DEMO_OUT))"

# pytest exits 5 when it collects no tests: reported, and kept as a failure.
test: $(TESTSTAMP)
	@$(VPY) -m pytest -q; rc=$$?; \
	if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; fi; \
	exit $$rc

bench: $(STAMP)
	$(ORGANOID) bench

clean:
	rm -rf build dist *.egg-info .pytest_cache $(DEMO_OUT)
	find . -path ./$(VENV) -prune -o \( -name __pycache__ -o -name '*.nbi' -o -name '*.nbc' \) -print \
	    | xargs rm -rf

distclean: clean
	rm -rf $(VENV)
