"""Time gs.fit of the paper's six models, free and mean-one, on 1000 and 10000 forces (best of R).

The forces are draws of the neutral-fractional law (alpha = 1.7, the paper's 2000 N steel pack),
normalized by their mean.  Prints the six-model time and each model's time (best of R repeats).
Compare with a baseline tree by running it alternately with that tree in a fresh process; the
editable install's finder shadows PYTHONPATH, hence -S and the site-packages on the path:

    python benchmarks/fit_paper_six.py [--repeats R]
    PYTHONPATH=<old tree>:benchmarks:<venv site-packages> python -S benchmarks/fit_paper_six.py [--repeats R]
"""

from __future__ import annotations

import argparse
import warnings

import granstat as gs
from timing import best_of


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    paper = list(gs.models.PAPER_MODELS)
    gs.fit(gs.models.get("neutral-fractional").rvs(500, alpha=1.7, scale=1.0, seed=1), models=paper)  # warm-up
    for n in (1000, 10000):
        f = gs.models.get("neutral-fractional").rvs(n, alpha=1.7, scale=1.0, seed=2026)
        f = f / f.mean()
        for mean_one in (False, True):
            six = best_of(lambda: gs.fit(f, models=paper, mean_one=mean_one), args.repeats)
            per = {m: round(best_of(lambda: gs.fit(f, models=[m], mean_one=mean_one), args.repeats), 3) for m in paper}
            print(f"n={n} mean_one={mean_one}: six models best of {args.repeats}: {six:.3f} s; per model {per}",
                  flush=True)


if __name__ == "__main__":
    main()
