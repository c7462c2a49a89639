#!/usr/bin/env python3
"""Checks the links of the rendered guide: every relative href and src of every HTML page under
the book's output directory names a file that exists there, and every #fragment names an id
(or a name) on the page it points at. Python 3.11, standard library only.

Usage: python3 .ci/book_links.py target/book

Not checked, by rule: links with a scheme (https:, mailto:, data:, javascript:), which leave
the book. A page with a <base href> (mdBook's 404 page) resolves its links against it, an
absolute path against the book's root. Prints `page: link (why)` for each broken one and fails.
"""

from __future__ import annotations

import sys
from html.parser import HTMLParser
from pathlib import Path
from urllib.parse import unquote, urlsplit


class Page(HTMLParser):
    """The ids, the links and the base of one HTML page."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.ids: set[str] = set()
        self.links: list[str] = []
        self.base: str | None = None

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        a = dict(attrs)
        for key in ("id", "name") if tag in ("a", "span", "div") else ("id",):
            if a.get(key):
                self.ids.add(a[key])
        if tag == "base" and a.get("href"):
            self.base = a["href"]
        for key in ("href", "src"):
            if tag == "base" or not a.get(key):
                continue
            self.links.append(a[key])


def main(root: Path) -> int:
    if not (root / "index.html").is_file():
        print(f"{root}: no index.html (was the book built?)", file=sys.stderr)
        return 1
    pages: dict[Path, Page] = {}
    for path in sorted(root.rglob("*.html")):
        p = Page()
        p.feed(path.read_text(encoding="utf-8"))
        pages[path.resolve()] = p
    broken = []
    checked = 0
    for path, page in pages.items():
        rel = path.relative_to(root.resolve())
        for link in page.links:
            parts = urlsplit(link)
            if parts.scheme or parts.netloc:
                continue  # leaves the book
            checked += 1
            if parts.path:
                if parts.path.startswith("/"):
                    target = root.resolve() / unquote(parts.path).lstrip("/")
                elif page.base is not None:
                    target = root.resolve() / page.base.lstrip("/") / unquote(parts.path)
                else:
                    target = path.parent / unquote(parts.path)
                target = target.resolve()
                if target.is_dir():
                    target = target / "index.html"
                if not target.exists():
                    broken.append(f"{rel}: {link} (no such file)")
                    continue
            else:
                target = path
            if parts.fragment:
                ids = pages.get(target)
                if ids is None:
                    if target.suffix == ".html":
                        broken.append(f"{rel}: {link} (not a page of the book)")
                elif unquote(parts.fragment) not in ids.ids:
                    broken.append(f"{rel}: {link} (no id {parts.fragment!r} on that page)")
    for b in broken:
        print(b)
    print(
        f"book links: {len(pages)} pages, {checked} relative links, {len(broken)} broken",
        file=sys.stderr,
    )
    return 1 if broken else 0


if __name__ == "__main__":
    if len(sys.argv) != 2:
        print(__doc__, file=sys.stderr)
        sys.exit(2)
    sys.exit(main(Path(sys.argv[1])))
