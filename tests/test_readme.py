"""The README's and the getting-started page's "Ten lines" run as they stand and print what their comments say."""

from __future__ import annotations

import contextlib
import io
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAGES = [ROOT / "README.md", ROOT / "docs" / "getting-started.md"]


def ten_lines(page: Path) -> str:
    """The first python block after the page's "## Ten lines" heading."""
    text = page.read_text()
    m = re.search(r"^## Ten lines\n.*?```python\n(.*?)```", text, flags=re.S | re.M)
    assert m, f"{page.name} has no '## Ten lines' section with a python block"
    return m.group(1)


@pytest.mark.parametrize("page", PAGES, ids=lambda p: p.name)
def test_ten_lines_print_their_comments(page):
    code = ten_lines(page)
    expected = [c.split(":")[0].strip() for line in code.splitlines() if line.startswith("print(")
                for c in [line.split("#", 1)[1]]]  # fmt: skip
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(code, str(page), "exec"), {})
    assert out.getvalue().split("\n")[: len(expected)] == expected


def test_the_two_pages_show_the_same_ten_lines():
    assert ten_lines(PAGES[0]) == ten_lines(PAGES[1])
