# polyworld: `make help` lists the targets. Each target makes its virtual environment on first use,
# with the tested versions of constraints.txt (RLlib: constraints-rllib.txt, in a venv of its own, since
# ray[rllib] pins another gymnasium). Installs go through uv, which installs in parallel.

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
RVENV  := .venv-rllib
RBIN   := $(RVENV)/bin
# uv reads no pip configuration: pass on the local wheel folder that pip is told of, if any
UV_LINKS := $(if $(PIP_FIND_LINKS),--find-links $(PIP_FIND_LINKS))
export SDL_VIDEODRIVER ?= dummy
export SDL_AUDIODRIVER ?= dummy

.PHONY: help demo demo-seeds test test-nojit lint docs test-rllib bench bench-rllib clean clean-numba

help:  ## list the targets
	@awk -F':.*## ' '/^[a-z-]+:.*## / {printf "  make %-12s %s\n", $$1, $$2}' $(MAKEFILE_LIST)

# $(1): venv folder, $(2): constraints file, $(3): what to install
define install
	test -x $(1)/bin/python || $(PYTHON) -m venv $(1)
	test -x $(1)/bin/uv || $(1)/bin/python -m pip install -q -c $(2) uv
	$(1)/bin/uv pip install -q --python $(1)/bin/python --compile-bytecode $(UV_LINKS) -c $(2) $(3)
	touch $@
endef

$(VENV)/.demo-stamp: pyproject.toml constraints.txt
	$(call install,$(VENV),constraints.txt,-e ".[demo]")

$(VENV)/.docs-stamp: pyproject.toml constraints.txt
	$(call install,$(VENV),constraints.txt,-e ".[docs]")

$(VENV)/.all-stamp: $(VENV)/.demo-stamp
	$(call install,$(VENV),constraints.txt,-e ".[all]")

# (a comma would split $(call)'s arguments: the extras go through a variable)
RLLIB_EXTRAS := -e ".[rllib,train,test]"
$(RVENV)/.stamp: pyproject.toml constraints-rllib.txt
	$(call install,$(RVENV),constraints-rllib.txt,$(RLLIB_EXTRAS))

demo: $(VENV)/.demo-stamp  ## train PPO on polyworld/Navigate-v0, evaluate it, record a GIF (agents/demo.py)
	$(BIN)/python agents/demo.py

demo-seeds: $(VENV)/.demo-stamp  ## the demo on training seeds 0-4, one after the other, and their table (agents/demo_seeds.py)
	$(BIN)/python agents/demo_seeds.py

lint: $(VENV)/.all-stamp  ## ruff (its rules are in pyproject.toml)
	$(BIN)/ruff check .

# --dist loadgroup: the tests of one xdist_group (the 3D kernels) share a worker, which compiles them once
test: lint $(VENV)/.all-stamp  ## ruff, the test suite, the geometry kernels once more as plain Python, then the docs
	$(BIN)/python -m pytest -q -n auto --dist loadgroup --durations=15
	$(MAKE) test-nojit
	$(MAKE) docs

test-nojit: $(VENV)/.all-stamp  ## the geometry tests with NUMBA_DISABLE_JIT=1, so coverage and tracebacks see the kernels
	NUMBA_DISABLE_JIT=1 $(BIN)/python -m pytest -q -n auto -m "not slow" tests/geometry

# -E: a fresh environment every time, so that a warning of an unchanged page is not hidden by the last build
docs: $(VENV)/.docs-stamp  ## the docs site into docs/_build/html (warnings are errors), then a check of its local links and images
	$(BIN)/python -m sphinx -E -W --keep-going -q -b html docs docs/_build/html
	$(BIN)/python docs/check_links.py docs/_build/html

# the gymnasium-facing env tests on RLlib's gymnasium, then tests/rllib one at a time (each starts Ray processes)
test-rllib: $(RVENV)/.stamp  ## Ray RLlib: env tests on its gymnasium, a two-node cluster on 127.0.0.1, a learning test
	$(RBIN)/python -m pytest -q -n auto tests/envs/test_navigate.py tests/envs/test_vector.py \
	  tests/envs/test_vector_seed_stride.py tests/envs/test_registry.py tests/sim/test_motion.py
	$(RBIN)/python -m pytest -q -p no:xdist --durations=5 tests/rllib

bench: $(VENV)/.all-stamp  ## every bench/*.py: figures as ratios to peers measured in the same run
	$(BIN)/uv pip install -q --python $(BIN)/python $(UV_LINKS) -c constraints.txt -e ".[bench]" \
	  || echo "coal (the 3D peer) could not be installed: bench/geometry.py runs without it"
	for b in geometry contact envs vector train scale multi; do $(BIN)/python bench/$$b.py || exit 1; done

bench-rllib: $(RVENV)/.stamp  ## RLlib's sampled env-steps/s beside SB3 PPO on the native vector env
	$(RBIN)/python bench/rllib.py

clean-numba:  ## drop every compiled kernel (the cache is stamped by the sources: never needed for correctness)
	test ! -x $(BIN)/python || $(BIN)/python -c "import polyworld; print(polyworld.clear_cache(), 'cached kernel files deleted')"
	find polyworld envs -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-numba  ## remove the virtual environments and build files
	rm -rf $(VENV) $(RVENV) build dist *.egg-info .pytest_cache docs/_build docs/environments
