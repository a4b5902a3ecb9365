"""The geometry layer never imports the simulation layer (see polyworld/__init__.py)."""

from __future__ import annotations

import json
import subprocess
import sys

GEOMETRY = ["errors", "constants", "_checks", "_numba", "_team", "results", "se2", "polygon", "decompose", "contact",
            "cspace", "gjk", "polyhedron", "batch", "crosscheck", "plot", "grid"]
SIMULATION = ["world", "families", "motion", "moving", "sweep", "multisweep", "multi", "planning", "tasks", "lidar", "raster", "render", "play", "_warmup", "envs"]


def test_geometry_modules_import_no_simulation_module():
    code = (
        "import json, sys\n"
        + "".join(f"import polyworld.{m}\n" for m in GEOMETRY)
        + "print(json.dumps(sorted(m for m in sys.modules if m.startswith('polyworld'))))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, check=True)
    loaded = set(json.loads(out.stdout.strip().splitlines()[-1]))
    assert {f"polyworld.{m}" for m in GEOMETRY} <= loaded
    leaked = sorted(m for m in loaded if m.count(".") and m.split(".")[1] in SIMULATION)
    assert leaked == [], f"geometry modules imported {leaked}"
    assert not any(m in loaded for m in ("torch", "stable_baselines3", "pygame"))


def test_every_module_is_in_one_layer():
    from pathlib import Path

    import polyworld

    names = {p.stem for p in Path(polyworld.__file__).parent.glob("*.py")} - {"__init__", "_registration"}
    assert names == set(GEOMETRY) | (set(SIMULATION) - {"envs"}), names ^ (set(GEOMETRY) | set(SIMULATION))
