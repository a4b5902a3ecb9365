"""The layers of polyworld as one rule, checked on the AST of every import (function-level ones too).

* ``polyworld.geometry`` imports only geometry and the base modules;
* ``polyworld.sim`` imports sim, geometry and the base;
* ``polyworld.view`` imports view, sim, geometry and the base, and nothing below it imports it;
* the base modules (``polyworld/*.py``) import only base modules;
* nothing in ``polyworld`` imports ``polyworld.envs`` (``envs/``) except :data:`ALIASES`
  (``polyworld._registration`` names the environments by strings, which are no imports);
* no module below ``polyworld.view`` imports torch, stable-baselines3, pygame or matplotlib;
* no import cycles among the modules of ``polyworld`` and ``polyworld.envs``.
"""

from __future__ import annotations

import ast
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

#: Layer -> the layers it may import (itself included).
ALLOWED = {
    "base": {"base"},
    "geometry": {"geometry", "base"},
    "sim": {"sim", "geometry", "base"},
    "view": {"view", "sim", "geometry", "base"},
    "envs": {"envs", "view", "sim", "geometry", "base"},
}
#: Modules of polyworld that may import polyworld.envs: documented aliases of an environment's module.
ALIASES = {"polyworld.multi": {"polyworld.envs.multi", "polyworld.envs.multi_vector"}}
#: Third-party packages that only the view layer and the environments may import.
HEAVY = ("torch", "stable_baselines3", "pygame", "matplotlib")


def module_name(path: Path, root: Path) -> str:
    """The import name of a source file of the checkout at ``root`` (``envs/x.py`` is ``polyworld.envs.x``)."""
    parts = list(path.relative_to(root).with_suffix("").parts)
    if parts[0] == "envs":
        parts = ["polyworld", *parts]
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def layer(module: str) -> str:
    parts = module.split(".")
    if len(parts) > 1 and parts[1] in ("geometry", "sim", "view", "envs"):
        return parts[1]
    return "base"


def imports(root: Path) -> dict[str, dict[str, int]]:
    """Module -> {imported name: line} for every ``import``/``from ... import`` anywhere in its AST.

    A name is resolved to the longest prefix that is a module of the checkout (``from
    polyworld.geometry import gjk`` imports ``polyworld.geometry.gjk``); third-party names
    are kept whole.
    """
    files = sorted((root / "polyworld").rglob("*.py")) + sorted((root / "envs").rglob("*.py"))
    modules = {module_name(f, root): f for f in files}

    def resolve(name: str) -> str:
        if not name.startswith("polyworld"):
            return name
        probe = name
        while probe and probe not in modules:
            probe = probe.rpartition(".")[0]
        return probe or name

    out = {}
    for mod, path in modules.items():
        package = mod if path.name == "__init__.py" else mod.rpartition(".")[0]
        found: dict[str, int] = {}
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                for alias in node.names:
                    found.setdefault(resolve(alias.name), node.lineno)
            elif isinstance(node, ast.ImportFrom):
                target = node.module or ""
                if node.level:
                    base = package
                    for _ in range(node.level - 1):
                        base = base.rpartition(".")[0]
                    target = f"{base}.{target}" if target else base
                for alias in node.names:
                    full = f"{target}.{alias.name}"
                    found.setdefault(resolve(full) if full in modules else resolve(target), node.lineno)
        found.pop(mod, None)
        out[mod] = found
    return out


def cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """The strongly connected components of more than one module (Tarjan's algorithm, iterative)."""
    index, low, stack, on, comps = {}, {}, [], set(), []
    for start in sorted(graph):
        if start in index:
            continue
        work = [(start, iter(sorted(d for d in graph[start] if d in graph)))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on.add(start)
        while work:
            v, children = work[-1]
            w = next(children, None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(d for d in graph[w] if d in graph))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    comps.append(sorted(comp))
    return comps


def violations(root: Path) -> list[str]:
    """Every import of the checkout at ``root`` that breaks the rule of the module docstring."""
    graph = imports(root)
    bad = []
    for mod, found in sorted(graph.items()):
        mine = layer(mod)
        for name, line in sorted(found.items()):
            where = f"{mod} (line {line}) imports {name}"
            if name.split(".")[0] in HEAVY and mine not in ("view", "envs"):
                bad.append(f"{where}: only polyworld.view and polyworld.envs may import {name.split('.')[0]}")
            if name != "polyworld" and not name.startswith("polyworld."):
                continue
            theirs = layer(name)
            if theirs == "envs" and mine != "envs":
                if name not in ALIASES.get(mod, ()):
                    bad.append(f"{where}: nothing in polyworld imports polyworld.envs but {sorted(ALIASES)}")
            elif theirs not in ALLOWED[mine]:
                bad.append(f"{where}: the {mine} layer may import {sorted(ALLOWED[mine])}, not {theirs}")
    bad += [f"import cycle: {' -> '.join(c)}" for c in cycles(graph)]
    return bad


def test_the_package_keeps_its_layers():
    assert violations(ROOT) == []


def test_every_subpackage_is_a_layer():
    """A new folder under polyworld/ needs a place in the rule before its modules can be judged."""
    folders = {p.name for p in (ROOT / "polyworld").iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    assert folders <= set(ALLOWED) - {"base"}, folders - set(ALLOWED)


@pytest.mark.parametrize(
    ("module", "planted", "message"),
    [
        ("polyworld/geometry/gjk.py", "def _planted():\n    from polyworld.view.render import Renderer\n", "geometry layer may import"),
        ("polyworld/geometry/grid.py", "def _planted():\n    from polyworld.sim import world\n", "geometry layer may import"),
        ("polyworld/sim/tasks.py", "def _planted():\n    import polyworld.envs.navigate\n", "nothing in polyworld imports polyworld.envs"),
        ("polyworld/sim/motion.py", "def _planted():\n    from ..view import plot\n", "sim layer may import"),
        ("polyworld/constants.py", "def _planted():\n    from polyworld.geometry import se2\n", "base layer may import"),
        ("polyworld/sim/world.py", "def _planted():\n    import torch\n", "may import torch"),
        ("polyworld/geometry/se2.py", "def _planted():\n    from polyworld.geometry.polygon import Polygon\n", "import cycle"),
    ],
)
def test_a_planted_wrong_import_is_found(tmp_path, module, planted, message):
    for folder in ("polyworld", "envs"):
        shutil.copytree(ROOT / folder, tmp_path / folder, ignore=shutil.ignore_patterns("__pycache__"))
    with open(tmp_path / module, "a") as f:
        f.write("\n\n" + planted)
    found = violations(tmp_path)
    assert any(message in v for v in found), found
