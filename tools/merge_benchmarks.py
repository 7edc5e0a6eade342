"""Assemble docs/benchmarks.md from the per-topic sections in docs/benchmarks/*.md.

Each benchmark script writes its measured results into its own section file;
this keeps docs/benchmarks.md the single page readers open.
"""

import pathlib

docs = pathlib.Path(__file__).resolve().parents[1] / "docs"
order = ["special", "fit", "dem", "lammps", "sweep"]
sections = sorted((docs / "benchmarks").glob("*.md"), key=lambda p: (order.index(p.stem) if p.stem in order else 99, p.stem))
header = (
    "# Benchmarks\n\n"
    "Measured results of the scripts in `benchmarks/`, each against a named baseline measured in the\n"
    "same run. Each section names the machine it ran on and says which targets were met and which were\n"
    "missed. Assembled from `docs/benchmarks/*.md` by `tools/merge_benchmarks.py`.\n"
)
# sections live one folder down: their relative image links point at ../_static
body = "\n\n".join(p.read_text().strip().replace("](../_static/", "](_static/") for p in sections)
(docs / "benchmarks.md").write_text(header + ("\n" + body + "\n" if body else ""))
print(f"merged {len(sections)} sections: {', '.join(p.stem for p in sections)}")
