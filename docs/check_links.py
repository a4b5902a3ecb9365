"""Check that every local link and image of the built docs site exists: ``python docs/check_links.py docs/_build/html``.

Reads every ``.html`` file under the folder and follows each ``href`` and ``src`` that is not
an absolute URL (``http:``, ``https:``, ``mailto:``, ``data:``, ...): the file it names must exist,
inside the site, and a fragment (``page.html#section``, ``#section``) must name an ``id`` of
that page.  Prints one line per broken reference and a summary; exits 1 if any is broken.
"""

from __future__ import annotations

import argparse
import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit

#: Attributes that name a resource, per tag.
LINK_ATTRS = {"a": "href", "link": "href", "img": "src", "script": "src", "source": "src", "iframe": "src"}


class _Page(HTMLParser):
    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.links: list[tuple[str, int]] = []
        self.ids: set[str] = set()

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        for key in ("id", "name"):
            if attrs.get(key):
                self.ids.add(attrs[key])
        attr = LINK_ATTRS.get(tag)
        if attr and attrs.get(attr):
            self.links.append((attrs[attr], self.getpos()[0]))


def parse(path: Path) -> _Page:
    page = _Page()
    page.feed(path.read_text(encoding="utf-8"))
    return page


def check(site: Path) -> tuple[list[str], int, int]:
    """(the broken references, the local references checked, the pages read) of the site."""
    site = site.resolve()
    pages = sorted(site.rglob("*.html"))
    parsed = {p: parse(p) for p in pages}
    broken, checked = [], 0
    for page, info in parsed.items():
        for link, line in info.links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc:  # http:, https:, mailto:, data:, //host/...
                continue
            checked += 1
            where = f"{page.relative_to(site)}:{line}: {link}"
            target = page if not parts.path else (page.parent / unquote(parts.path)).resolve()
            if target.is_dir():
                target = target / "index.html"
            if site not in target.parents and target != site:
                broken.append(f"{where}: outside the site ({target})")
            elif not target.is_file():
                broken.append(f"{where}: no file {target.relative_to(site)}")
            elif parts.fragment and target.suffix == ".html":
                ids = parsed[target].ids if target in parsed else parse(target).ids
                if unquote(parts.fragment) not in ids:
                    broken.append(f"{where}: no id {parts.fragment!r} in {target.relative_to(site)}")
    return broken, checked, len(pages)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("site", type=Path, help="the built HTML folder (docs/_build/html)")
    a = p.parse_args(argv)
    if not (a.site / "index.html").is_file():
        p.error(f"site (current value: {str(a.site)!r}) must be a built HTML folder with an index.html")
    broken, checked, n_pages = check(a.site)
    for line in broken:
        print(line)
    print(f"{n_pages} pages, {checked} local links and images checked, {len(broken)} broken")
    return 1 if broken else 0


if __name__ == "__main__":
    sys.exit(main())
