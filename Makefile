# make demo   - the main job: train PPO on polyworld/Navigate-v0, evaluate, record (agents/demo.py)
# make test   - the test suite (with numba, then the geometry kernels once more as plain Python)
# make bench  - benchmarks in bench/, figures as ratios to peers measured in the same run
# Each target makes .venv on first use, installs the package with the tested versions and
# compiles the everyday numba kernels into the cache once (polyworld/_warmup.py).

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed-stamp
export SDL_VIDEODRIVER ?= dummy
export SDL_AUDIODRIVER ?= dummy

.PHONY: demo test test-nojit bench clean clean-numba

$(STAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(BIN)/python -m pip install -q -c constraints.txt -e ".[all]"
	$(BIN)/python -m polyworld._warmup
	touch $(STAMP)

demo: $(STAMP)
	$(BIN)/python agents/demo.py

test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2
	$(MAKE) test-nojit

# The numba kernels once more as plain Python, so coverage and tracebacks see them.
test-nojit: $(STAMP)
	NUMBA_DISABLE_JIT=1 $(BIN)/python -m pytest -q -n 2 -m "not slow" tests/geometry

bench: $(STAMP)
	$(BIN)/python bench/geometry.py
	test ! -f bench/envs.py || $(BIN)/python bench/envs.py
	test ! -f bench/vector.py || $(BIN)/python bench/vector.py
	test ! -f bench/train.py || $(BIN)/python bench/train.py

# Drop every compiled kernel (never needed for correctness: the cache is stamped with a
# hash of all sources, so an edit anywhere recompiles; this frees disk or forces a cold start).
clean-numba:
	test ! -x $(BIN)/python || $(BIN)/python -c "import polyworld; print(polyworld.clear_cache(), 'cached kernel files deleted')"
	find polyworld envs -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-numba
	rm -rf $(VENV) build *.egg-info .pytest_cache
