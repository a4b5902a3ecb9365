"""The environment pages of the docs: one page per registered ID, generated at every build.

At ``builder-inited`` this writes ``environments/<id>.md`` for every ``polyworld/`` ID of
Gymnasium's registry (:mod:`polyworld._registration` registers them), and
``environments/index.md`` listing them in registration order.  A page holds:

* the GIF of the scripted expert (``img/envs/<id>.gif``) and the spaces recorded with it
  (``img/envs/index.json``), both written by ``docs/make_env_gifs.py``;
* the registration: ``gym.make`` and ``gym.make_vec`` lines, arguments, step limit, class;
* its baseline rows: ``benchmark.json`` (``agents/benchmark.py``) and, for level families,
  ``levels_benchmark/table.md`` (``agents/levels_benchmark.py``);
* the specification: its class's docstring (Gymnasium's Markdown format), Sphinx roles
  turned into MyST's.

A missing GIF, spaces entry or specification section is a Sphinx warning (an error under
``-W``) that names the command to run.  The folder ``environments/`` is generated: it is not
in git, and pages of IDs no longer registered are removed.
"""

from __future__ import annotations

import importlib
import inspect
import json
import re
from pathlib import Path

from markdown_docstrings import myst_roles

DOCS = Path(__file__).resolve().parents[1]
NAMESPACE = "polyworld/"
OUT = "environments"
#: The sections every environment's docstring specifies (Gymnasium's env pages have them too).
SECTIONS = ("Description", "Action Space", "Observation Space", "Rewards", "Starting State", "Episode End", "Arguments",
            "Version History")  # fmt: skip
GIF_COMMAND = "python docs/make_env_gifs.py --missing"
#: "mean ± std" between no-break spaces, so that a table cell never breaks it over two lines.
PM = "\u00a0±\u00a0"


def registered_ids() -> list[str]:
    """Every polyworld ID of Gymnasium's registry, in registration order."""
    import gymnasium as gym

    import polyworld  # noqa: F401  (registers the IDs)

    return [env_id for env_id in gym.registry if env_id.startswith(NAMESPACE)]


def slug(env_id: str) -> str:
    """``polyworld/NavigateMaze-v0`` -> ``navigatemaze-v0``: the page's and the GIF's name."""
    if not env_id.startswith(NAMESPACE):
        raise ValueError(f"env_id (current value: {env_id!r}) must start with {NAMESPACE!r}")
    return env_id[len(NAMESPACE) :].lower()


def gif_path(docs: Path, env_id: str) -> Path:
    return docs / "img" / "envs" / f"{slug(env_id)}.gif"


def meta_path(docs: Path) -> Path:
    """The JSON of what ``make_env_gifs.py`` recorded per ID: spaces, steps and success of the GIF's episode."""
    return docs / "img" / "envs" / "index.json"


def load_meta(docs: Path) -> dict:
    path = meta_path(docs)
    return json.loads(path.read_text()) if path.exists() else {}


def describe_space(space) -> str:
    """A space in a line: ``Box(-1.0, 1.0, (3,), float32)``, ``Discrete(9)``, ``Dict(image: Box(...), ...)``."""
    from gymnasium import spaces

    if isinstance(space, spaces.Box):
        low, high = (float(f"{v:.4g}") for v in (space.low.min().item(), space.high.max().item()))
        return f"Box({low}, {high}, {space.shape}, {space.dtype})"
    if isinstance(space, spaces.Dict):
        return "Dict(" + ", ".join(f"{k}: {describe_space(v)}" for k, v in space.spaces.items()) + ")"
    return str(space)


def describe_spaces(env_id: str) -> dict:
    """The action and observation spaces of ``gym.make(env_id)``, described (what ``index.json`` holds)."""
    import gymnasium as gym

    env = gym.make(env_id)
    try:
        return {"action_space": describe_space(env.action_space), "observation_space": describe_space(env.observation_space)}
    finally:
        env.close()


def entry_class(spec):
    """The class of a registration's string entry point (imported; nothing compiles on import)."""
    module, _, name = spec.entry_point.partition(":")
    return getattr(importlib.import_module(module), name)


def split_docstring(cls) -> tuple[str, str, list[str]]:
    """(summary line, the rest, the ``## `` headings of the rest) of a class's docstring."""
    doc = inspect.getdoc(cls) or ""
    summary, _, rest = doc.partition("\n")
    headings = re.findall(r"^## +(.+?) *$", rest, flags=re.M)
    return summary.strip(), rest.strip(), headings


def _fmt_kwargs(kwargs: dict) -> str:
    return ", ".join(f"`{k}={v!r}`" for k, v in kwargs.items()) or "none"


def _benchmark_rows(env_id: str, bench: dict) -> list[str]:
    rows = [r for r in bench.get("rows", []) if r["env_id"] == env_id]
    if not rows:
        return []
    best = {(b["env_id"], b["algo"]) for b in bench.get("best", [])}
    out = [
        "| algorithm | success | SPL | collisions | mean return | training steps | training time (s) | seeds |",
        "|---|---|---:|---:|---:|---:|---:|---|",
    ]
    for r in rows:
        trained = bool(r.get("seeds"))
        success = f"{r['success_mean']:.2f}{PM}{r['success_std']:.2f}" if trained else f"{r['success_mean']:.2f}"
        algo = f"**{r['algo']}**" if (env_id, r["algo"]) in best else r["algo"]
        steps = f"{r['timesteps']:,}" if r.get("timesteps") else "-"
        wall = f"{r['train_wall_time_s']:.0f}" if r.get("train_wall_time_s") else "-"
        seeds = " ".join(map(str, r["seeds"])) if trained else "-"
        out.append(f"| {algo} | {success} | {r['spl']:.2f} | {r['collision_rate']:.2f} | {r['mean_return']:.1f} | "
                   f"{steps} | {wall} | {seeds} |")  # fmt: skip
    episodes = sorted({r["n_episodes"] for r in rows})
    return [
        f"Held-out planner tasks ({', '.join(map(str, episodes))} episodes, deterministic policy; `agents/evaluate.py "
        "--tasks fresh`), mean ± std over the training seeds; *planner* is the scripted expert and *random* a uniform "
        "policy.  The best trained algorithm is in bold.  Made by `python agents/benchmark.py`; every ID's rows are on "
        "the [benchmarks page](../benchmarks.md).",
        "",
        *out,
    ]


def _levels_rows(kwargs: dict, table: str) -> list[str]:
    """The rows of ``levels_benchmark/table.md`` for the family of a plain level ID (its only argument)."""
    family = kwargs.get("family")
    if family is None or set(kwargs) != {"family"}:
        return []
    lines = [line for line in table.splitlines() if line.startswith("|")]
    if len(lines) < 2:
        return []
    header = [c.strip() for c in lines[0].strip("|").split("|")]
    rows = [[c.strip() for c in line.strip("|").split("|")] for line in lines[2:]]
    rows = [r for r in rows if r and r[0] == family]
    if not rows:
        return []
    keep = range(1, len(header))
    out = ["| " + " | ".join(header[i] for i in keep) + " |", "|" + "---|" * len(keep)]
    out += ["| " + " | ".join(r[i].replace(" +- ", PM) for i in keep) + " |" for r in rows]
    return [
        "PPO trained on `start_level=0, num_levels=N` and evaluated deterministically on 100 tasks of the training "
        "split and 100 of unseen levels (`start_level=1000000`); mean ± std over the seeds.  Made by "
        "`python agents/levels_benchmark.py`.",
        "",
        *out,
    ]


def env_page(env_id: str, spec, meta: dict, bench: dict, levels_table: str, first_page_of: dict) -> tuple[str, list[str]]:
    """The Markdown of one ID's page and the problems found (each a warning of the build)."""
    problems = []
    cls = entry_class(spec)
    summary, body, headings = split_docstring(cls)
    missing = [s for s in SECTIONS if s not in headings]
    if missing:
        problems.append(f"{env_id}: the docstring of {cls.__module__}.{cls.__qualname__} has no section {missing} "
                        f"(it specifies the environment's page: {list(SECTIONS)})")  # fmt: skip
    gif = gif_path(DOCS, env_id)
    info = meta.get(env_id)
    if not gif.exists():
        problems.append(f"{env_id}: no GIF at {gif.relative_to(DOCS.parent)}: run `{GIF_COMMAND}`")
    if info is None:
        problems.append(f"{env_id}: no entry in {meta_path(DOCS).relative_to(DOCS.parent)}: run `{GIF_COMMAND}`")
        info = {}
    name = env_id[len(NAMESPACE) :]
    vec = spec.vector_entry_point
    lines = [f"# {name}", "", summary, ""]
    if gif.exists():
        steps, ok = info.get("steps"), info.get("success")
        caption = "The scripted expert (`env.unwrapped.expert_action()`, the lattice planner's certified path)"
        if steps is not None:
            caption += f", reset with seed {info.get('seed')}: {'reaches the goal' if ok else 'ends'} after {steps} steps"
        lines += [f":::{{figure}} ../img/envs/{gif.name}", f":alt: {name}: an episode of the scripted expert",
                  ":width: 320px", "", caption + ".", ":::", ""]  # fmt: skip
    lines += [
        "| | |",
        "|---|---|",
        f"| Make | `gym.make(\"{env_id}\")` |",
    ]
    if vec is not None:
        lines.append(f"| Vector env | `gym.make_vec(\"{env_id}\", num_envs=8, vectorization_mode=\"vector_entry_point\")` |")
    lines += [
        f"| Action space | `{info.get('action_space', '?')}` |",
        f"| Observation space | `{info.get('observation_space', '?')}` |",
        f"| Registered arguments | {_fmt_kwargs(spec.kwargs)} |",
        f"| Max episode steps | {spec.max_episode_steps} |",
        f"| Class | `{cls.__module__}.{cls.__qualname__}` |",
        "",
    ]
    base = next((b for b in cls.__mro__[1:] if b in first_page_of), None)  # a class with a page of its own
    if base is not None:
        shared = first_page_of[base]
        lines += [f"`{cls.__qualname__}` is a `{base.__qualname__}`: where the specification below says "
                  f"*{base.__qualname__}'s*, it is on the page of [{shared[len(NAMESPACE):]}]({slug(shared)}.md).", ""]  # fmt: skip
    baseline = _benchmark_rows(env_id, bench) or _levels_rows(spec.kwargs, levels_table)
    lines += ["## Baselines", ""]
    lines += baseline or ["No baseline has been trained on this ID yet."]
    lines += ["", myst_roles(body), ""]
    return "\n".join(lines), problems


def index_page(ids: list[str], specs: dict, meta: dict) -> str:
    lines = [
        "# Environments",
        "",
        "Every ID registered by `import polyworld`, each with a page: an episode of the scripted expert, the action "
        "and observation spaces, the registered arguments, the baselines and the full specification.  Every ID also "
        "has a batched vector environment (`gym.make_vec(..., vectorization_mode=\"vector_entry_point\")`).",
        "",
        "| ID | registered arguments | action space | observation space | max steps |",
        "|---|---|---|---|---:|",
    ]
    for env_id in ids:
        info = meta.get(env_id, {})
        lines.append(f"| [{env_id[len(NAMESPACE):]}]({slug(env_id)}.md) | {_fmt_kwargs(specs[env_id].kwargs)} | "
                     f"`{info.get('action_space', '?')}` | `{info.get('observation_space', '?')}` | "
                     f"{specs[env_id].max_episode_steps} |")  # fmt: skip
    lines += ["", "```{toctree}", ":hidden:", "", *(slug(i) for i in ids), "```", ""]
    return "\n".join(lines)


def _write(path: Path, text: str) -> None:
    """Write only when the text changed, so that Sphinx rebuilds only changed pages."""
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def generate(srcdir: Path) -> list[str]:
    """Write the pages into ``srcdir/environments``; returns the problems found."""
    import gymnasium as gym

    ids = registered_ids()
    specs = {i: gym.spec(i) for i in ids}
    meta = load_meta(DOCS)
    bench_path, levels_path = DOCS / "benchmark.json", DOCS / "levels_benchmark" / "table.md"
    bench = json.loads(bench_path.read_text()) if bench_path.exists() else {}
    levels_table = levels_path.read_text() if levels_path.exists() else ""
    first_page_of: dict = {}
    for i in ids:
        first_page_of.setdefault(entry_class(specs[i]), i)
    out = srcdir / OUT
    out.mkdir(exist_ok=True)
    problems, pages = [], {"index.md"}
    for i in ids:
        text, found = env_page(i, specs[i], meta, bench, levels_table, first_page_of)
        problems += found
        _write(out / f"{slug(i)}.md", text)
        pages.add(f"{slug(i)}.md")
    _write(out / "index.md", index_page(ids, specs, meta))
    for stale in out.glob("*.md"):
        if stale.name not in pages:
            stale.unlink()
    return problems


def _builder_inited(app):
    from sphinx.util import logging

    logger = logging.getLogger(__name__)
    for problem in generate(Path(app.srcdir)):
        logger.warning(problem, type="polyworld", subtype="envs")


def setup(app):
    app.connect("builder-inited", _builder_inited)
    return {"parallel_read_safe": True, "parallel_write_safe": True, "version": "1"}
