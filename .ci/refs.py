#!/usr/bin/env python3
"""Fails on any reference to a file that the repository does not hold.

Scans every tracked text file (the guide, the READMEs, shell scripts, YAML, SQL, the
dashboard's assets, and the prose of programs: the comments of Rust files, the comments and
docstrings of Python files) for tokens that name a file, and prints `file:line: token` for each one that resolves to
nothing. Python 3.11, standard library only. Usage: python3 .ci/refs.py [--verbose] [--root DIR]

What is a reference (the token is a run of path characters, a trailing `#fragment` or `:line`
dropped):
  - a path: it holds a '/' and ends in a file extension (`crates/kernel/src/lib.rs`,
    `docs/model.md`, `../openapi.yaml`);
  - a bare name of one of the repository's own kinds of file (`README.md`, `SUMMARY.md`,
    `queue.rs`, `openapi.yaml`): see SOURCE_KINDS.

Where it may resolve, in this order:
  1. the repository root;
  2. the citing file's directory;
  3. the citing file's package (the nearest directory above it with a Cargo.toml) and its
     src/, so that a crate's `tests/leases.rs` or `cmd/serve.rs` is found from anywhere in it;
  4. a bare name only: a tracked file of that name anywhere, because a comment that says
     "queue.rs" or "REPRODUCTION.md" names the file, not a path to it.
A token with a glob (`tests/*.rs`) must match at least one tracked file.

What is not a reference, by rule (not by a list of files):
  - anything inside a URL (`scheme://...`): another site's page;
  - media types (`application/vnd.apache.parquet`, `text/csv`): a top-level type of the
    IANA registry, a '/', a subtype: what a response is, not where a file is;
  - absolute paths (`/etc/...`, `/tmp/x.db`, `/api/v1/jobs/1/points.csv`) and home paths
    (`~/...`): places on a running machine or routes of the API, never files of a clone;
  - paths under a directory that .gitignore ignores (`target/book/index.html`): build outputs;
  - tokens with a template or shell placeholder (`{id}`, `<name>`, `$VAR`, `%F`, `...`): a
    pattern a reader fills in, not a file;
  - bare names of other kinds (`fig1.csv`, `lab.db`, `cert.pem`, `x.parquet`): the files a
    user writes with a command, which no clone holds.
A line may opt out with the marker `refs: not a file` (for text that quotes a missing path on
purpose, such as this checker's own tests); nothing in the tree needs it today.
"""

from __future__ import annotations

import fnmatch
import io
import re
import subprocess
import sys
import tokenize
from pathlib import Path, PurePosixPath

ROOT = Path(__file__).resolve().parent.parent

# The documents and programs the repository is made of: a bare name of one of these kinds is
# a reference. (Markup and style sheets are not among them: a bare `output.html` is more often a
# key, such as book.toml's `[output.html]` table, and the assets are cited by their paths.)
SOURCE_KINDS = {
    "md", "rs", "toml", "yaml", "yml", "sh", "py", "js", "sql", "sbatch", "service",
}

# Metasyntactic words a path is written with when it stands for any file (`DIR/NAME.json`,
# `figNN.png`, `migrations/NNNN_*.sql`): capitals a reader replaces, not a name.
METASYNTAX = re.compile(r"(?<![A-Z])(?:DIR|FILE|NAME|PATH|N{2,})(?![A-Z])")

# A run of characters a path is written with. The extension is letters first, so that
# numbers (1.5, 0.5.4, 1/4.5e8) are never taken for files.
TOKEN = re.compile(r"[A-Za-z0-9_.~/*\-+{}<>$%@]+")
EXTENSION = re.compile(r"\.([A-Za-z][A-Za-z0-9]{0,7})$")
URL = re.compile(r"[A-Za-z][A-Za-z0-9+.\-]*://[^\s)\]>'\"`]*")
PLACEHOLDER = re.compile(r"[{}<>$%@]|\.\.\.")
MEDIA_TYPE = re.compile(
    r"^(?:application|audio|font|image|message|model|multipart|text|video)/[A-Za-z0-9.+\-]+$"
)
OPT_OUT = "refs: not a file"


def tracked_files() -> list[str]:
    out = subprocess.run(
        ["git", "ls-files", "-z"], cwd=ROOT, check=True, capture_output=True
    ).stdout
    return [p for p in out.decode("utf-8").split("\0") if p]


def ignored(paths: list[str]) -> set[str]:
    """The paths of `paths` that .gitignore ignores (build outputs, local databases)."""
    # A path that climbs out of the repository would make git refuse the whole list.
    paths = [p for p in paths if p and not p.startswith(("../", "/"))]
    if not paths:
        return set()
    r = subprocess.run(
        ["git", "check-ignore", "--no-index", "--stdin", "-z"],
        cwd=ROOT,
        input="\0".join(paths).encode("utf-8"),
        capture_output=True,
    )
    return {p for p in r.stdout.decode("utf-8").split("\0") if p}


def text_of(path: Path) -> str | None:
    """The file as text, or None for a binary file (a NUL byte, or not UTF-8)."""
    data = path.read_bytes()
    if b"\0" in data[:8192]:
        return None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError:
        return None


def rust_comments(text: str) -> list[str]:
    """Each line of a Rust file reduced to its comments (`//`, `///`, `//!`, `/* */`).

    String literals are data a program handles at run time (the files it writes into an output
    directory, a test's scratch names), and the paths of `include_str!` and `mod` the compiler
    checks itself, so only the prose of comments is read for references.
    """
    out: list[list[str]] = [[]]
    i, n, depth = 0, len(text), 0
    while i < n:
        c = text[i]
        if c == "\n":
            out.append([])
            i += 1
        elif depth:  # inside a block comment (they nest in Rust)
            if text.startswith("*/", i):
                depth -= 1
                i += 2
            elif text.startswith("/*", i):
                depth += 1
                i += 2
            else:
                out[-1].append(c)
                i += 1
        elif text.startswith("//", i):
            end = text.find("\n", i)
            end = n if end < 0 else end
            out[-1].append(text[i:end])
            i = end
        elif text.startswith("/*", i):
            depth = 1
            i += 2
        elif c == '"' or (c == "r" and re.match(r'r#*"', text[i:i + 8])
                          and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_"))):
            # A string, plain or raw: skipped, its newlines kept.
            if c == "r":
                hashes = len(re.match(r"r(#*)", text[i:]).group(1))
                close = '"' + "#" * hashes
                end = text.find(close, i + 2 + hashes)
                end = n if end < 0 else end + len(close)
            else:
                j = i + 1
                while j < n and text[j] != '"':
                    j += 2 if text[j] == "\\" else 1
                end = min(j + 1, n)
            out.extend([] for _ in range(text.count("\n", i, end)))
            i = end
        elif c == "'":
            # A char literal ('"', '\'') is skipped; a lifetime ('a) is not a literal.
            m = re.match(r"'(?:\\.[^']*|[^\\'])'", text[i:i + 12])
            i += len(m.group(0)) if m else 1
        else:
            i += 1
    return ["".join(parts) for parts in out]


def python_prose(text: str) -> list[str]:
    """Each line of a Python file reduced to its prose: comments and docstrings (a string that
    is a statement of its own). Other strings are data, as in Rust (a test's fixture files,
    the paths a script writes); a file that does not tokenize is read whole."""
    lines = text.splitlines()
    out: list[list[str]] = [[] for _ in lines]
    try:
        tokens = list(tokenize.generate_tokens(io.StringIO(text).readline))
    except (tokenize.TokenError, SyntaxError):
        return lines
    statement_start = True
    for tok in tokens:
        if tok.type == tokenize.COMMENT or (tok.type == tokenize.STRING and statement_start):
            for n, part in enumerate(tok.string.split("\n")):
                row = tok.start[0] - 1 + n
                if row < len(out):
                    out[row].append(part)
        if tok.type in (tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT):
            statement_start = True
        elif tok.type not in (tokenize.NL, tokenize.COMMENT):
            statement_start = False
    return [" ".join(parts) for parts in out]


def package_of(rel: PurePosixPath, files: set[str]) -> PurePosixPath:
    """The nearest directory at or above `rel`'s with a Cargo.toml (the root at worst)."""
    for parent in rel.parents:
        manifest = "Cargo.toml" if str(parent) == "." else f"{parent}/Cargo.toml"
        if manifest in files:
            return parent
    return PurePosixPath(".")


def normal(p: PurePosixPath) -> str | None:
    """`p` with `.` and `..` folded; None when it climbs out of the repository."""
    parts: list[str] = []
    for part in p.parts:
        if part in ("", "."):
            continue
        if part == "..":
            if not parts:
                return None
            parts.pop()
        else:
            parts.append(part)
    return "/".join(parts)


def candidates(token: str) -> list[str]:
    """The token, cut to what names a file: quotes, brackets, punctuation and fragments off."""
    token = token.split("#", 1)[0]
    token = re.sub(r":\d+(:\d+)?$", "", token)
    token = token.rstrip(".,;:!?-")
    token = token.lstrip("-+")
    return [token] if token else []


class Checker:
    def __init__(self) -> None:
        self.files = set(tracked_files())
        self.dirs = {str(PurePosixPath(f).parent) for f in self.files}
        for d in list(self.dirs):
            p = PurePosixPath(d)
            self.dirs.update(str(q) for q in p.parents)
        self.by_name: dict[str, list[str]] = {}
        for f in self.files:
            self.by_name.setdefault(PurePosixPath(f).name, []).append(f)

    def exists(self, rel: str) -> bool:
        return rel in self.files or rel.rstrip("/") in self.dirs

    def resolves(self, token: str, citing: PurePosixPath) -> bool:
        package = package_of(citing, self.files)
        bases = [PurePosixPath("."), citing.parent, package, package / "src"]
        for base in bases:
            rel = normal(base / token)
            if rel is None:
                continue
            if "*" in token:
                if any(fnmatch.fnmatchcase(f, rel) for f in self.files):
                    return True
            elif self.exists(rel):
                return True
        # A bare name names a file of the repository wherever it is ("queue.rs", "README.md").
        return "/" not in token and token in self.by_name

    def references(self, line: str) -> list[str]:
        line = URL.sub(" ", line)
        out = []
        for m in TOKEN.finditer(line):
            for token in candidates(m.group(0)):
                if token.startswith(("/", "~")) or PLACEHOLDER.search(token):
                    continue
                if METASYNTAX.search(token) or MEDIA_TYPE.match(token):
                    continue
                ext = EXTENSION.search(token)
                if not ext:
                    continue
                if "/" not in token and ext.group(1) not in SOURCE_KINDS:
                    continue
                if "/" not in token and token.startswith("."):
                    continue  # `.rs`, `.md`: a kind of file, not a file
                out.append(token)
        return out

    def run(self, verbose: bool) -> int:
        found: list[tuple[str, int, str, str]] = []  # file, line, token, resolved path
        checked = 0
        for f in sorted(self.files):
            text = text_of(ROOT / f)
            if text is None:
                continue
            checked += 1
            citing = PurePosixPath(f)
            if f.endswith(".rs"):
                lines = rust_comments(text)
            elif f.endswith(".py"):
                lines = python_prose(text)
            else:
                lines = text.splitlines()
            for n, line in enumerate(lines, 1):
                if OPT_OUT in line:
                    continue
                for token in self.references(line):
                    if not self.resolves(token, citing):
                        found.append((f, n, token, normal(citing.parent / token) or token))
        # Build outputs and local files are not references: drop what .gitignore ignores,
        # read as from the root and from the citing directory.
        missing = []
        skip = ignored(sorted({t for _, _, t, _ in found} | {p for *_, p in found}))
        for f, n, token, path in found:
            if token in skip or path in skip:
                continue
            missing.append(f"{f}:{n}: {token}")
        for m in missing:
            print(m)
        if verbose or missing:
            print(
                f"refs: {checked} tracked text files, {len(missing)} reference(s) to a file "
                "the repository does not hold",
                file=sys.stderr,
            )
        return 1 if missing else 0


if __name__ == "__main__":
    args = sys.argv[1:]
    if "--root" in args:  # another checkout (the checker's own test, .ci/refs_test.py)
        ROOT = Path(args[args.index("--root") + 1]).resolve()
    sys.exit(Checker().run("--verbose" in args))
