# make demo   - the main job: train PPO on polyworld/Navigate-v0, evaluate, record (agents/demo.py)
# make test   - the test suite (with numba, then the geometry kernels once more as plain Python)
# make bench  - benchmarks in bench/, figures as ratios to peers measured in the same run
# make test-rllib  - Ray RLlib: its own .venv-rllib (constraints-rllib.txt), the env tests on its
#                    gymnasium, a two-node cluster on 127.0.0.1 and the learning test (agents/rllib_train.py)
# make bench-rllib - bench/rllib.py: RLlib's sampled env-steps/s beside SB3 PPO on the native vector env
# Each target makes .venv (or .venv-rllib) on first use and installs the package with the tested versions.
# .venv comes in two steps: make demo installs what the demo needs (the demo extra: train + video) and
# compiles the everyday numba kernels into the cache once (polyworld/warmup.py) while pip installs
# that extra on the other core; make test and make bench add the rest (the all extra) and compile
# every module of site-packages to .pyc (PYC_ALL).

PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
# .venv with the demo extra and the warm kernel cache (make demo), then with every extra (make test)
DSTAMP := $(VENV)/.demo-stamp
STAMP  := $(VENV)/.installed-stamp
PIP    := $(BIN)/python -m pip install -q -c constraints.txt
# The demo extra (torch & co) without .pyc at install time (--no-compile: about a third of pip's time
# for it); PYC_DEMO then compiles the modules that the demo imports, beside the warm-up, so that no run
# compiles them again, even where Python writes no .pyc itself (PYTHONDONTWRITEBYTECODE).  Besides
# the eager imports, those that training, evaluating and recording import on first use: torch._dynamo
# (torch.optim's constructors import it, and it imports sympy: 4-5 s of compiling in every process
# without them), typeguard (tyro's parser), matplotlib's Agg backend, imageio's plugins and the image
# formats PIL registers first; what is left compiles in ~0.1-0.3 s (PIL's other formats, tyro's backends).
DEMO_IMPORTS := torch torch._dynamo stable_baselines3 stable_baselines3.common.env_util stable_baselines3.common.callbacks \
                matplotlib.pyplot matplotlib.backends.backend_agg imageio.v2 imageio.plugins.pillow imageio.plugins.ffmpeg \
                imageio_ffmpeg PIL.ImageDraw PIL.PngImagePlugin PIL.GifImagePlugin PIL.JpegImagePlugin PIL.BmpImagePlugin \
                PIL.PpmImagePlugin tyro typeguard rich tqdm
PYC_DEMO := MPLBACKEND=Agg $(BIN)/python -c 'import importlib, py_compile, sys; \
	[importlib.import_module(m) for m in sys.argv[1:]]; \
	files = {getattr(m, "__file__", None) or "" for m in list(sys.modules.values())}; \
	[py_compile.compile(f, quiet=2) for f in files if f.endswith(".py") and "site-packages" in f]' $(DEMO_IMPORTS)
# Every module of site-packages to .pyc (make test's install): pip compiles what it installs for the
# all extra, but the demo extra's packages came with --no-compile and PYC_DEMO covers the demo's imports
# only (the tests import more of those packages: sb3_contrib, tensorboard, more of torch).  In a
# fresh .venv some 5,800 of its ~11,000 files have no .pyc yet: ~22 s on 2 cores (files with a fresh
# .pyc are skipped).  A few packages ship test or template files that are not valid Python: they stay
# without .pyc, as pip leaves them (compile_dir returns False, quietly; their SyntaxWarnings are
# silenced); anything that stops compileall itself (no such folder, a worker that dies) fails the recipe.
PYC_ALL := $(BIN)/python -W ignore::SyntaxWarning -c 'import compileall, os, sysconfig; site = sysconfig.get_paths()["purelib"]; \
	os.listdir(site); compileall.compile_dir(site, quiet=2, workers=2)'
# Ray RLlib lives in a venv of its own: ray[rllib] pins gymnasium (1.2.2), constraints.txt has 1.4.0.
RVENV  := .venv-rllib
RBIN   := $(RVENV)/bin
RSTAMP := $(RVENV)/.installed-stamp
export SDL_VIDEODRIVER ?= dummy
export SDL_AUDIODRIVER ?= dummy

.PHONY: demo test test-nojit test-rllib bench bench-rllib clean clean-numba

# 1. the package and its own dependencies (and pyyaml, which numba imports when it is there: installed
#    now, it is never half-written while the warm-up imports numba);
# 2. the warm-up in the background while pip installs the demo extra's packages ("polyworld[demo]":
#    the editable install of step 1 satisfies polyworld, so pip adds the extra's packages only and
#    leaves the package the warm-up imports alone) and PYC_DEMO compiles the demo's imports;
#    the recipe fails if either side fails.
$(DSTAMP): pyproject.toml constraints.txt
	test -x $(BIN)/python || $(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install -q --upgrade pip
	$(PIP) -e . pyyaml
	$(BIN)/python -m polyworld.warmup & warm=$$!; \
	  $(PIP) --no-compile "polyworld[demo]" && $(PYC_DEMO); pip=$$?; wait $$warm; warm=$$?; test $$pip = 0 && test $$warm = 0
	touch $(DSTAMP)

$(STAMP): $(DSTAMP)
	$(PIP) "polyworld[all]"
	$(PYC_ALL)
	touch $(STAMP)

$(RSTAMP): pyproject.toml constraints-rllib.txt
	test -x $(RBIN)/python || $(PYTHON) -m venv $(RVENV)
	$(RBIN)/python -m pip install -q --upgrade pip
	$(RBIN)/python -m pip install -q -c constraints-rllib.txt -e ".[rllib,train,test]"
	touch $(RSTAMP)

demo: $(DSTAMP)
	$(BIN)/python agents/demo.py

# --dist loadgroup: the 3D tests share one worker (xdist_group "kernels3d"), so that a cold cache
# compiles the 3D kernels (about 20 s) once, not once per worker
test: $(STAMP)
	$(BIN)/python -m pytest -q -n 2 --dist loadgroup
	$(MAKE) test-nojit

# The numba kernels once more as plain Python, so coverage and tracebacks see them.
test-nojit: $(STAMP)
	NUMBA_DISABLE_JIT=1 $(BIN)/python -m pytest -q -n 2 -m "not slow" tests/geometry

# The environment and vector tests on RLlib's gymnasium (gymnasium-facing files of tests/envs; the
# geometry, world, planner and renderer tests do not depend on gymnasium's version), then
# tests/rllib (cluster, learning, bad input) one at a time: each starts Ray processes of its own.
RLLIB_ENV_TESTS := tests/envs/test_navigate.py tests/envs/test_vector.py tests/envs/test_vector_seed_stride.py \
                   tests/envs/test_registry.py tests/sim/test_motion.py
test-rllib: $(RSTAMP)
	$(RBIN)/python -m pytest -q -n 2 $(RLLIB_ENV_TESTS)
	$(RBIN)/python -m pytest -q -p no:xdist --durations=5 tests/rllib

bench-rllib: $(RSTAMP)
	$(RBIN)/python bench/rllib.py

bench: $(STAMP)
	$(BIN)/python -m pip install -q -c constraints.txt -e ".[bench]" || echo "coal (the 3D peer) could not be installed: bench/geometry.py runs without it"
	$(BIN)/python bench/geometry.py
	$(BIN)/python bench/contact.py
	test ! -f bench/envs.py || $(BIN)/python bench/envs.py
	test ! -f bench/vector.py || $(BIN)/python bench/vector.py
	test ! -f bench/train.py || $(BIN)/python bench/train.py
	test ! -f bench/scale.py || $(BIN)/python bench/scale.py

# Drop every compiled kernel (never needed for correctness: the cache is stamped with a
# hash of all sources, so an edit anywhere recompiles; this frees disk or forces a cold start).
clean-numba:
	test ! -x $(BIN)/python || $(BIN)/python -c "import polyworld; print(polyworld.clear_cache(), 'cached kernel files deleted')"
	find polyworld envs -name '*.nbi' -delete -o -name '*.nbc' -delete

clean: clean-numba
	rm -rf $(VENV) $(RVENV) build *.egg-info .pytest_cache
