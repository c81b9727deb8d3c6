"""Tutorial 5: reproducing the thesis.

``equivsys reproduce`` recomputes the thesis's tables from first principles and prints them
beside the published numbers. ``equivsys reproduce all`` runs every target (Table 3.2,
Tables 4.1/4.2, chapter VI with Table 6.1; several minutes) and writes ``report.html``: every
row coloured by its verdict from the tolerance table ``equivsys.reproduce.verdicts``, the
figures inlined, and the errata of ``docs/errata.md`` under the rows they explain. Here we
run the quick part, one target at a time, with ``--report``:

1. Table 3.2 (section III-A-1): the first-order LMS demonstration;
2. Tables 4.1 and 4.2 (chapter IV): the realization algorithms on exact and inexact data;
3. read the verdicts back from Python and draw them.

Run it with ``python docs/tutorials/05_reproduce_the_thesis.py``. Output goes to the folder
named by the environment variable ``EQUIVSYS_TUTORIAL_OUT`` (default: ``_out`` next to this
file).
"""

# %% [1] Table 3.2 from the command line
# The same as typing: equivsys reproduce table-3.2 --report --out DIR
import os
import subprocess
import sys
from pathlib import Path

from matplotlib.figure import Figure

HERE = Path(__file__).resolve().parent
OUT = Path(os.environ.get("EQUIVSYS_TUTORIAL_OUT", HERE / "_out"))
OUT.mkdir(parents=True, exist_ok=True)


def equivsys(*args):
    r = subprocess.run([sys.executable, "-m", "equivsys", *args], capture_output=True,
                       text=True, check=True)
    # "wrote PATH" is kept for files only: the closing "wrote DIR: file, file" is shown
    # as "(in DIR: file, file)"
    lines = [f"(in {ln[6:]})" if ln.startswith("wrote ") and Path(ln[6:].split(": ")[0]).is_dir()
             else ln for ln in r.stdout.splitlines()]
    return "\n".join(lines)


print(equivsys("reproduce", "table-3.2", "--out", str(OUT / "table-3.2"), "--report"))

# %% [2] Tables 4.1 and 4.2
for t in ("table-4.1", "table-4.2"):
    text = equivsys("reproduce", t, "--out", str(OUT / t), "--report")
    print("\n".join(line for line in text.splitlines() if line.startswith(("|", "wrote"))))

# %% [3] The verdicts, from Python
# verdicts() scores a page's rows with the one tolerance table; a row is reproduced, explained
# by an erratum, open (outside its tolerance) or information only.
from equivsys.reproduce.verdicts import VERDICTS, verdicts  # noqa: E402

counts = {}
for t in ("table-3.2", "table-4.1", "table-4.2"):
    page = (OUT / t / f"{t}.md").read_text()
    c = dict.fromkeys(VERDICTS, 0)
    for _, rows in verdicts(t, page):
        for row in rows:
            c[row.verdict] += 1
            if row.verdict != "info":
                print(f"{t:10s} {row.cells[0]:42s} {row.verdict}")
    counts[t] = c

fig = Figure(figsize=(6, 2.6), layout="constrained")
ax = fig.subplots()
left = [0] * len(counts)
for v, colour in zip(VERDICTS, ("tab:green", "gold", "tab:red", "lightgrey"), strict=True):
    widths = [counts[t][v] for t in counts]
    ax.barh(list(counts), widths, left=left, color=colour, label=v)
    left = [a + b for a, b in zip(left, widths, strict=True)]
ax.invert_yaxis()
ax.set_xlabel("table rows")
ax.legend(ncols=4, fontsize=8)
path = OUT / "verdicts.png"
fig.savefig(path, dpi=100)
print(f"wrote {path}")
