"""The docs' machinery: the API page names every public name, every registered ID gets a complete page
with its GIF, the recorded spaces are the environments' own, and the link check finds what is broken.

``make docs`` builds the site itself (Sphinx, warnings as errors) after the test suite.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

import gymnasium as gym
import pytest

import polyworld
import polyworld.multi

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
sys.path.insert(0, str(DOCS / "_ext"))
sys.path.insert(0, str(DOCS))

import check_links  # noqa: E402
import markdown_docstrings  # noqa: E402
import polyworld_envs  # noqa: E402

#: Largest GIF of an environment page, in bytes.
MAX_GIF_BYTES = 300_000
DIRECTIVE = re.compile(r"^\.\. (?:auto(?:class|function|exception|data)|py:data):: +(\S+)", re.M)


def documented_names() -> list[str]:
    return DIRECTIVE.findall((DOCS / "api.md").read_text())


def test_api_page_documents_every_public_name_once():
    public = [f"polyworld.{n}" for n in polyworld.__all__] + [f"polyworld.multi.{n}" for n in polyworld.multi.__all__]
    names = documented_names()
    assert sorted(set(public) - set(names)) == [], "public names missing from docs/api.md"
    assert sorted(set(names) - set(public)) == [], "docs/api.md documents names that are not public"
    assert len(names) == len(set(names)), "a name documented twice"


def test_myst_roles_outside_code_fences_only():
    text = "See :class:`polyworld.World` and :py:func:`f`.\n```python\n>>> x = ':class:`kept`'\n```\n``:mod:`lit` ``"
    out = markdown_docstrings.myst_roles(text)
    assert "{class}`polyworld.World`" in out and "{py:func}`f`" in out
    assert "':class:`kept`'" in out  # inside the fence: untouched


def test_markdown_docstrings_are_told_apart():
    assert markdown_docstrings.is_markdown(["Summary.", "", "## Description", "text"])
    assert not markdown_docstrings.is_markdown(["Summary.", "", "```python", "## a comment", "```"])
    assert not markdown_docstrings.is_markdown(["Summary.", "", "Examples", "--------"])
    assert markdown_docstrings.headings_as_rubrics("## Spaces\n```\n## kept\n```") == "```{rubric} Spaces\n```\n```\n## kept\n```"


def test_every_registered_id_has_a_complete_page(tmp_path):
    ids = polyworld_envs.registered_ids()
    assert "polyworld/Navigate-v0" in ids and len(ids) == len(set(ids))
    problems = polyworld_envs.generate(tmp_path)
    assert problems == []
    pages = {p.name for p in (tmp_path / "environments").glob("*.md")}
    assert pages == {"index.md"} | {f"{polyworld_envs.slug(i)}.md" for i in ids}
    index = (tmp_path / "environments" / "index.md").read_text()
    for env_id in ids:
        page = (tmp_path / "environments" / f"{polyworld_envs.slug(env_id)}.md").read_text()
        assert f"../img/envs/{polyworld_envs.slug(env_id)}.gif" in page
        assert f'gym.make("{env_id}")' in page and "## Baselines" in page and "## Version History" in page
        assert f"({polyworld_envs.slug(env_id)}.md)" in index
    # a page of an ID no longer registered is removed
    (tmp_path / "environments" / "gone-v0.md").write_text("# gone")
    polyworld_envs.generate(tmp_path)
    assert not (tmp_path / "environments" / "gone-v0.md").exists()


def test_the_baselines_reach_the_pages():
    bench = json.loads((DOCS / "benchmark.json").read_text())
    rows = polyworld_envs._benchmark_rows("polyworld/Navigate-v0", bench)
    assert any(r.startswith("| ppo |") or r.startswith("| **ppo** |") for r in rows)
    assert not [r for r in rows if re.search(r"\b[0-9a-f]{7}\b", r)], "a commit hash on a page"
    table = "| family | seeds | test success |\n|---|---|---|\n| clutter | 3 | 1.00 +- 0.00 |\n| mazes | 3 | 0.50 +- 0.10 |"
    levels = polyworld_envs._levels_rows({"family": "mazes"}, table)
    assert levels[-1] == f"| 3 | 0.50{polyworld_envs.PM}0.10 |"
    assert polyworld_envs._levels_rows({"family": "mazes", "observation_mode": "image+vector"}, table) == []


def test_a_missing_gif_is_a_problem(tmp_path, monkeypatch):
    monkeypatch.setattr(polyworld_envs, "DOCS", tmp_path)
    problems = polyworld_envs.generate(tmp_path)
    assert any("polyworld/Navigate-v0: no GIF" in p and polyworld_envs.GIF_COMMAND in p for p in problems)


def test_gifs_are_small_and_none_is_left_over():
    gifs = {p.stem for p in (DOCS / "img" / "envs").glob("*.gif")}
    assert gifs == {polyworld_envs.slug(i) for i in polyworld_envs.registered_ids()}
    for p in (DOCS / "img" / "envs").glob("*.gif"):
        assert p.stat().st_size <= MAX_GIF_BYTES, p.name
        assert p.read_bytes()[:6] == b"GIF89a"


@pytest.mark.slow
@pytest.mark.parametrize("env_id", polyworld_envs.registered_ids())
def test_recorded_spaces_are_the_environments(env_id):
    meta = polyworld_envs.load_meta(DOCS)
    assert env_id in meta, f"run python docs/make_env_gifs.py --missing ({env_id} has no entry)"
    recorded = {k: meta[env_id][k] for k in ("action_space", "observation_space")}
    assert recorded == polyworld_envs.describe_spaces(env_id), f"run python docs/make_env_gifs.py --spaces-only --ids {env_id}"


def test_describe_space():
    box = gym.spaces.Box(-1.0, 1.0, (3,), dtype="float32")
    assert polyworld_envs.describe_space(box) == "Box(-1.0, 1.0, (3,), float32)"
    assert polyworld_envs.describe_space(gym.spaces.Discrete(9)) == "Discrete(9)"
    assert polyworld_envs.describe_space(gym.spaces.Dict({"a": box})) == "Dict(a: Box(-1.0, 1.0, (3,), float32))"


def test_link_check_finds_what_is_broken(tmp_path):
    (tmp_path / "sub").mkdir()
    (tmp_path / "index.html").write_text(
        '<a href="sub/a.html#x">ok</a><img src="pic.png"><a href="https://example.org/none">web</a>'
        '<a href="#top" id="top">self</a><a href="mailto:x@example.org">mail</a>'
    )
    (tmp_path / "sub" / "a.html").write_text('<h1 id="x">a</h1><a href="../index.html">up</a><a href="b.html">b</a>'
                                             '<a href="../index.html#nowhere">n</a><a href="../../out.html">o</a>')  # fmt: skip
    broken, checked, pages = check_links.check(tmp_path)
    assert pages == 2 and checked == 7
    assert sorted(b.split(": ", 2)[1] for b in broken) == ["../../out.html", "../index.html#nowhere", "b.html", "pic.png"]
    (tmp_path / "pic.png").write_bytes(b"\x89PNG")
    for name in ("b.html", "../out.html"):
        (tmp_path / "sub" / name).write_text("<p>b</p>")
    assert len(check_links.check(tmp_path)[0]) == 2  # the missing id and the file outside the site
    assert check_links.main([str(tmp_path)]) == 1


def test_changelog_is_keep_a_changelog_and_the_docs_include_it():
    text = (ROOT / "CHANGELOG.md").read_text()
    assert text.startswith("# Changelog") and "keepachangelog.com" in text
    assert f"## [{polyworld.__version__}]" in text
    assert "../CHANGELOG.md" in (DOCS / "changelog.md").read_text()
