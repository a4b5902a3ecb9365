"""``run_main``: an agents/ script's ``main(argv)`` in the test's own process.

A subprocess run (``test_agents.run_script``) pays 5-8 s of imports (torch, SB3,
torch._dynamo, matplotlib) before the script does anything; most tests check what a
script does, not how Python starts it, so they call its ``main`` here.  A few tests
keep the subprocess, to check the scripts as a user runs them (``python agents/<script>.py``:
train.py, evaluate.py and record.py in ``test_agents.py``, the demo, the bad arguments;
the zoo in ``test_zoo.py``, as importing rl_zoo3 would patch gymnasium here).

A run sees what the subprocess saw (cwd the repository root, ``sys.argv`` the script's
command line, headless SDL) and puts back what a script changes for the whole process:
cwd, ``sys.argv``, ``sys.path``, ``os.environ``, the global RNGs of random, numpy and torch,
torch's thread count, matplotlib's backend (if pyplot was loaded before; the scripts select
Agg, which a headless process gets anyway) and its figures (the new ones are closed).
Left as they are: modules imported, and the writer thread of a ``--tensorboard-log`` run.
"""

from __future__ import annotations

import importlib
import os
import random
import sys
from pathlib import Path
from typing import Any, NamedTuple

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
AGENTS = ROOT / "agents"
if str(AGENTS) not in sys.path:
    sys.path.insert(0, str(AGENTS))


class Ran(NamedTuple):
    """What a script's ``main`` returned and printed (``stdout`` as the subprocess run's)."""

    stdout: str
    result: Any


class _State:
    """Process-wide state that a script changes, saved on entry and put back on exit."""

    def __enter__(self):
        import torch  # every script trains or loads a torch model: imported here, its state is known

        self.cwd = os.getcwd()
        self.argv = list(sys.argv)
        self.path = list(sys.path)
        self.environ = dict(os.environ)
        self.rng = random.getstate(), np.random.get_state(), torch.random.get_rng_state()
        self.threads = torch.get_num_threads()
        self.backend, self.figures = None, set()
        if "matplotlib.pyplot" in sys.modules:  # else the scripts' matplotlib.use("Agg") is the first choice
            import matplotlib
            import matplotlib.pyplot as plt

            self.backend, self.figures = matplotlib.get_backend(), set(plt.get_fignums())
        return self

    def __exit__(self, *exc):
        import torch

        os.chdir(self.cwd)
        sys.argv[:] = self.argv
        sys.path[:] = self.path
        os.environ.clear()
        os.environ.update(self.environ)
        random.setstate(self.rng[0])
        np.random.set_state(self.rng[1])
        torch.random.set_rng_state(self.rng[2])
        torch.set_num_threads(self.threads)
        if "matplotlib.pyplot" in sys.modules:
            import matplotlib
            import matplotlib.pyplot as plt

            for num in set(plt.get_fignums()) - self.figures:
                plt.close(num)
            if self.backend is not None and matplotlib.get_backend() != self.backend:
                plt.switch_backend(self.backend)
        return False


@pytest.fixture
def run_main(capsys):
    """``run_main("train.py", *args)``: the script's ``main`` on ``args`` (str'd), in this process.

    Fails the test with the script's own exception if it raises, as ``run_script`` fails it
    on a non-zero exit status; returns a :class:`Ran`.
    """

    def run(script: str, *args) -> Ran:
        argv = [str(a) for a in args]
        module = importlib.import_module(Path(script).stem)
        capsys.readouterr()  # the test's own output so far is not the script's
        with _State():
            os.chdir(ROOT)
            sys.argv[:] = [str(AGENTS / script), *argv]
            os.environ.update(SDL_VIDEODRIVER="dummy", SDL_AUDIODRIVER="dummy")
            if script == "multi_train.py":  # its main takes the parsed Args: `main(tyro.cli(Args))`
                import tyro

                result = module.main(tyro.cli(module.Args, args=argv))
            else:
                result = module.main(argv)
        return Ran(capsys.readouterr().out, result)

    return run
