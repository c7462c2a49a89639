"""Writes python/examples/fig1_and_basins.ipynb from the cells below (unexecuted).

The notebook is kept as the output of this script so that its cells can be reviewed as
Python; run ``python python/examples/make_notebook.py`` after changing them.
"""

from __future__ import annotations

from pathlib import Path

import nbformat

CELLS: list[tuple[str, str]] = [
    (
        "markdown",
        """# Fig. 1 and a basin scan from Python

This notebook drives a rotorsweep server with the `rotorsweep` client (docs/python.md): it
submits the paper's fig. 1 preset (a bifurcation diagram over the rotation speed ratio `s`,
alpha = 0.5), draws it with matplotlib from the tidy samples table, and then scans the basins
of attraction along `s`: at every value the same random initial conditions, grouped into
attractors by the server's `/basins` analysis.

Settings come from the environment: `ROTORSWEEP_URL` and `ROTORSWEEP_TOKEN` name the server
and the token; `ROTORSWEEP_EXAMPLE_NUMERICS` (a JSON object of `numerics` fields) and
`ROTORSWEEP_EXAMPLE_STEP` (the grid step of `s`) shrink the run, as CI does (.ci/python.sh).
Without them the notebook computes the paper's numerics (docs/model.md section 6).""",
    ),
    (
        "code",
        """import json
import os

import matplotlib.pyplot as plt
import rotorsweep

client = rotorsweep.Client(
    os.environ.get("ROTORSWEEP_URL", "http://127.0.0.1:8080"),
    token=os.environ.get("ROTORSWEEP_TOKEN"),
)
# {} keeps the preset's numerics, the paper's.
numerics = json.loads(os.environ.get("ROTORSWEEP_EXAMPLE_NUMERICS", "{}"))
step = os.environ.get("ROTORSWEEP_EXAMPLE_STEP")
client.me()""",
    ),
    ("markdown", "## Fig. 1: the bifurcation diagram over s"),
    (
        "code",
        """overrides = {"numerics": numerics}
if step:
    overrides["sweep"] = [{"param": "s", "start": 0.1, "stop": 4.5, "step": float(step)}]
fig1 = client.submit(overrides, preset="fig1", name="notebook fig. 1").wait(progress=True)
samples = fig1.samples_frame()
samples.head()""",
    ),
    (
        "code",
        """fig, (ax_x, ax_y) = plt.subplots(2, 1, sharex=True, figsize=(9, 6))
ax_x.scatter(samples["s"], samples["x"], s=0.2, c="k", linewidths=0)
ax_y.scatter(samples["s"], samples["y"], s=0.2, c="k", linewidths=0)
ax_x.set_ylabel("X")
ax_y.set_ylabel("Y")
ax_y.set_xlabel("s")
ax_x.set_title(f"Fig. 1, job {fig1.id}: Poincare samples against s (alpha = 0.5)")
plt.show()""",
    ),
    (
        "code",
        """points = fig1.points_frame()
print(points["regime"].value_counts().head(8).to_string())
fig1.diagram(width=900, height=600)  # the server's own drawing, coloured by regime""",
    ),
    ("markdown", "## A basin scan along s"),
    (
        "code",
        """samples_per_value = int(os.environ.get("ROTORSWEEP_EXAMPLE_SAMPLES", "32"))
scan = client.submit(
    {
        "name": "notebook basins",
        "model": {"alpha": 0.5},
        "numerics": numerics,
        "sweep": [{"param": "s", "start": 1.5, "stop": 4.5, "step": float(step or 0.1)}],
        "basins": {"samples": samples_per_value, "seed": 1, "x0": [-1, 1], "y0": [-1, 1]},
    }
).wait(progress=True)
shares = scan.basins_frame()
shares.head()""",
    ),
    (
        "code",
        """table = shares.pivot_table(index="value", columns="attractor", values="share", fill_value=0)
names = shares.drop_duplicates("attractor").set_index("attractor")["regime"]
fig, ax = plt.subplots(figsize=(9, 4))
# A legend entry for the attractors that hold a quarter of the samples somewhere ("_" hides).
big = table.max() >= 0.25
labels = [f"{a}: {names[a]}" if big[a] else f"_{a}" for a in table.columns]
ax.stackplot(table.index, table.T.values, labels=labels)
ax.set_xlabel("s")
ax.set_ylabel("basin share")
ax.set_ylim(0, 1)
ax.legend(loc="center left", bbox_to_anchor=(1, 0.5), fontsize="small")
ax.set_title(f"Basins along s, {samples_per_value} initial conditions a value (job {scan.id})")
plt.show()
events = scan.basins()["events"]
print(f"{len(events)} events:", events[:5])""",
    ),
]


def main() -> None:
    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {
        "name": "python3",
        "display_name": "Python 3",
        "language": "python",
    }
    for kind, source in CELLS:
        if kind == "markdown":
            nb.cells.append(nbformat.v4.new_markdown_cell(source))
        else:
            nb.cells.append(nbformat.v4.new_code_cell(source))
    # Stable ids, so that regenerating an unchanged notebook changes nothing.
    for k, cell in enumerate(nb.cells):
        cell["id"] = f"cell-{k}"
    out = Path(__file__).with_name("fig1_and_basins.ipynb")
    nbformat.write(nb, out)


if __name__ == "__main__":
    main()
