#!/usr/bin/env python3
"""The reference checker (.ci/refs.py) on a small repository of its own: it must name every
missing file it is shown, with file:line, and none of the things its rules exclude.
Usage: python3 .ci/refs_test.py"""

import subprocess
import sys
import tempfile
import unittest
from pathlib import Path

REFS = Path(__file__).resolve().parent / "refs.py"

# The fixture's missing files are named through MD so that this file itself cites none
# of them (it is scanned like every other file of the repository).
MD = ".md"

FILES = {
    "Cargo.toml": "[workspace]\n",
    ".gitignore": "/target\n*.db\n",
    "README.md": "\n".join([
        "See docs/model.md and docs/gone.md.",                      # 1: the second is missing
        "The numerics are in MODEL" + MD + ".",                      # 2: bare, missing
        "Read [the guide](docs/model.md#2-equations), README.md.",  # 3: fine
        "https://example.org/docs/missing.md is another site.",     # 4: URL
        "Logs go to /var/log/rotor/x.log; data to ~/rotor/y.md.",   # 5: absolute, home
        "The book is built into target/book/index.html.",           # 6: ignored output
        "Write DIR/NAME.json or figures/figNN.png or {id}/x.md.",   # 7: placeholders
        "Every tests/*.rs; no crates/*/NOPE" + MD + ".",             # 8: glob matches / none
        "Then run `rotorsweep sweep --out fig1.csv` into lab.db.",  # 9: a user's files
        "Served as application/vnd.apache.parquet, see docs/pq.md", # 10: a media type; missing
    ]) + "\n",
    "docs/model.md": "# Model\n\nSee ../README.md and REPRODUCTION.md.\n",  # 3: a bare name, missing
    "tests/a.rs": "\n".join([
        "//! The contract is docs/api.md.",                    # 1: missing
        'const P: &str = "out/missing.md"; // and src/lib.rs',  # 2: string skipped, comment
        "/* block: docs/model.md */ fn f() {}",                 # 3: fine
        "fn g<'a>(x: &'a str) -> char { '\"' } // docs/x.md",   # 4: after a char literal
    ]) + "\n",
    "scripts/x.py": '"""See docs/nope.md."""\nOUT = "docs/nothere.md"  # docs/also.md\n',
    "crates/k/Cargo.toml": "[package]\n",
    "crates/k/src/lib.rs": "//! See tests/t.rs, queue.rs and http/gone.rs.\n",  # the third
    "crates/k/src/queue.rs": "\n",
    "crates/k/tests/t.rs": "//! Tests of src/queue.rs (docs/model.md section 3).\n",
}

EXPECTED = {
    "README.md:1: docs/gone.md",
    "README.md:2: MODEL" + MD,
    "README.md:8: crates/*/NOPE" + MD,
    "README.md:10: docs/pq.md",
    "docs/model.md:3: REPRODUCTION.md",
    "tests/a.rs:1: docs/api.md",
    "tests/a.rs:2: src/lib.rs",
    "tests/a.rs:4: docs/x.md",
    "crates/k/src/lib.rs:1: http/gone.rs",
    "scripts/x.py:1: docs/nope.md",
    "scripts/x.py:2: docs/also.md",
}


class RefsTest(unittest.TestCase):
    def test_names_every_missing_file_and_nothing_else(self):
        with tempfile.TemporaryDirectory() as d:
            root = Path(d)
            for name, text in FILES.items():
                (root / name).parent.mkdir(parents=True, exist_ok=True)
                (root / name).write_text(text)
            subprocess.run(["git", "init", "-q"], cwd=root, check=True)
            subprocess.run(["git", "add", "-A"], cwd=root, check=True)
            r = subprocess.run([sys.executable, str(REFS), "--root", d],
                               capture_output=True, text=True)
            found = set(r.stdout.splitlines())
            self.assertEqual(found, EXPECTED, r.stdout + r.stderr)
            self.assertEqual(r.returncode, 1)
            # Once the missing files exist (or the citations go), it passes.
            for line in EXPECTED:
                path = line.split(": ", 1)[1]
                if "*" in path:
                    path = "crates/k/NOPE" + MD
                target = root / ("crates/k/src" if path.startswith("http/") else "") / path
                target.parent.mkdir(parents=True, exist_ok=True)
                target.write_text("\n")
            subprocess.run(["git", "add", "-A"], cwd=root, check=True)
            r = subprocess.run([sys.executable, str(REFS), "--root", d],
                               capture_output=True, text=True)
            self.assertEqual(r.returncode, 0, r.stdout + r.stderr)


if __name__ == "__main__":
    unittest.main(verbosity=2)
