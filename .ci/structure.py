#!/usr/bin/env python3
"""Structure checks of the Rust sources (Python 3.11, stdlib only), run by .ci/run.

1. No Rust source file over MAX_LINES lines (src/, tests/, examples/, benches/ of every crate
   and of the root package): a longer file is split by concern.
2. No circle of modules that import each other within a crate: module `a` naming `crate::b`
   (or `super::b`) while `b`, directly or through others, names `crate::a`. The shared piece
   moves down to a module both use. Only paths written `crate::...` and `super::...` between
   the files of one crate's src/ count (a parent reaching its own child by name does not);
   the crate root (lib.rs, main.rs) is the facade that re-exports, and is left out. An inline
   `mod` block (a file's tests) is read as its file, so its `super::` names the file's parent:
   such a path may miss an edge, or add one to the parent.

Prints every finding and exits 1 if there is one; prints a one-line summary and exits 0 if not.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

MAX_LINES = 700


ROOT = Path(__file__).resolve().parent.parent


def rust_files() -> list[Path]:
    """The tracked and untracked-but-not-ignored .rs files of the repository."""
    out = subprocess.run(
        ["git", "ls-files", "--cached", "--others", "--exclude-standard", "*.rs"],
        cwd=ROOT,
        check=True,
        capture_output=True,
        text=True,
    ).stdout
    return sorted(ROOT / p for p in out.splitlines() if (ROOT / p).is_file())


def long_files(files: list[Path]) -> list[str]:
    found = []
    for f in files:
        rel = f.relative_to(ROOT).as_posix()
        n = len(f.read_text(encoding="utf-8").splitlines())
        if n > MAX_LINES:
            found.append(f"{rel}: {n} lines (at most {MAX_LINES})")
    return found


# --- module graph ----------------------------------------------------------------------------

COMMENT = re.compile(r"(?<![:\"'])//.*$", re.M)
STRING = re.compile(r'"(?:\\.|[^"\\])*"')
USE = re.compile(r"\buse\s+([^;]*);", re.S)
PATH = re.compile(r"\b((?:crate|super)(?:\s*::\s*(?:super|\w+))+)")


def strip(text: str) -> str:
    """Source without comments and string literals (doc comments name modules too)."""
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = STRING.sub('""', text)
    return COMMENT.sub("", text)


def expand_use(tree: str) -> list[str]:
    """`crate::{a::X, b::{c, d}}` -> ["crate::a::X", "crate::b::c", "crate::b::d"]."""
    tree = re.sub(r"\s+as\s+\w+", "", tree)  # `x as y`: the path is x's
    tree = re.sub(r"\s+", "", tree)

    def split_top(s: str) -> list[str]:
        parts, depth, cur = [], 0, ""
        for ch in s:
            if ch == "," and depth == 0:
                parts.append(cur)
                cur = ""
                continue
            depth += ch == "{"
            depth -= ch == "}"
            cur += ch
        if cur:
            parts.append(cur)
        return parts

    def walk(prefix: str, s: str) -> list[str]:
        i = s.find("{")
        if i < 0:
            return [prefix + s]
        head, inner = s[:i], s[i + 1 : s.rfind("}")]
        out = []
        for part in split_top(inner):
            out += walk(prefix + head, part)
        return out

    return walk("", tree)


def module_of(src: Path, f: Path) -> tuple[str, ...] | None:
    """The module path of file `f` under a crate's `src` (() for the root); None for a file
    that is not a module of the crate (src/bin/*)."""
    rel = f.relative_to(src).with_suffix("").parts
    if rel and rel[0] == "bin":
        return None
    if rel in (("lib",), ("main",)):
        return ()
    if rel[-1] == "mod":
        rel = rel[:-1]
    return tuple(rel)


def edges_of(mod: tuple[str, ...], text: str, modules: set[tuple[str, ...]]):
    """(target module, path as written) for every crate::/super:: path of a file."""
    text = strip(text)
    paths = []
    for m in USE.finditer(text):
        tree = m.group(1).strip()
        if tree.startswith(("crate", "super")):
            paths += expand_use(tree)
    body = USE.sub("", text)
    paths += [re.sub(r"\s+", "", p) for p in PATH.findall(body)]
    # A file module's `super` is its parent; a mod.rs is its directory's module itself.
    for p in paths:
        parts = p.split("::")
        if parts[0] == "crate":
            base, rest = (), parts[1:]
        else:
            base = mod
            rest = parts
            while rest and rest[0] == "super":
                base = base[:-1]
                rest = rest[1:]
        target = base
        for k in range(len(rest), 0, -1):
            if base + tuple(rest[:k]) in modules:
                target = base + tuple(rest[:k])
                break
        if target not in (mod, ()):
            yield target, p


def circles(files: list[Path]) -> list[str]:
    crates: dict[Path, list[Path]] = {}
    for f in files:
        parts = f.relative_to(ROOT).parts
        if "src" not in parts:
            continue
        src = ROOT.joinpath(*parts[: parts.index("src") + 1])
        crates.setdefault(src, []).append(f)
    found = []
    for src, fs in sorted(crates.items()):
        mods = {module_of(src, f): f for f in fs if module_of(src, f) is not None}
        modules = set(mods)
        graph: dict[tuple[str, ...], dict[tuple[str, ...], str]] = {m: {} for m in modules}
        for m, f in mods.items():
            if m == ():
                continue
            # A module reaching its parent (`super::Route` from crates/server/src/http/audit.rs) is an edge like
            # any other; the parent reaching its child by name is not seen (module docs).
            for target, path in edges_of(m, f.read_text(encoding="utf-8"), modules):
                graph[m].setdefault(target, path)
        for scc in strongly_connected(graph):
            if len(scc) < 2:
                continue
            crate = src.parent.relative_to(ROOT).as_posix()
            names = sorted("::".join(m) for m in scc)
            detail = "; ".join(
                f"{'::'.join(a)} -> {'::'.join(b)} ({graph[a][b]})"
                for a in sorted(scc)
                for b in sorted(graph[a])
                if b in scc
            )
            found.append(f"{crate or '.'}: modules importing each other: {', '.join(names)}: {detail}")
    return found


def strongly_connected(graph):
    """Tarjan's strongly connected components."""
    index: dict = {}
    low: dict = {}
    stack: list = []
    on: set = set()
    out = []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in graph.get(v, {}):
            if w not in graph:
                continue
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            scc = []
            while True:
                w = stack.pop()
                on.discard(w)
                scc.append(w)
                if w == v:
                    break
            out.append(scc)

    sys.setrecursionlimit(10_000)
    for v in sorted(graph):
        if v not in index:
            visit(v)
    return out


def main() -> int:
    files = rust_files()
    problems = long_files(files) + circles(files)
    for p in problems:
        print(p)
    if problems:
        print(f"structure: {len(problems)} problem(s)")
        return 1
    print(f"structure: {len(files)} Rust files, none over {MAX_LINES} lines, no module circles")
    return 0


if __name__ == "__main__":
    sys.exit(main())
