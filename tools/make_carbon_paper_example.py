"""Write granstat/data/carbon_paper/: a SYNTHETIC carbon-paper experiment (marks, calibrations, metadata).

Nothing here is measured.  The files imitate the experiment of Vargas et al.
(2003), Fig. 5 -- beads on carbon paper on the bottom piston, three independent
runs, forces read from mark areas through a single-bead calibration -- so
that the docs and tests can show the ``csv`` source's mark options on data
whose true forces are known.

Forces (``--forces dem``, the default)
    The bottom-wall contact forces (particle id -1) of granstat's own DEM:
    ``gs.open_source("dem", material="steel", loads=[800.0], seed=s,
    width_diameters=100)`` for seeds 1, 2, 3 (one run each; 1032 spheres of
    1 cm in a 2D box 100 diameters wide, so about 90 bottom contacts a run).
    With ``--forces qmodel`` (a fallback for when the DEM is not usable) the
    forces are instead drawn from the q-model density with k = 3,
    P(f) = 27/2 f^2 exp(-3 f), times a mean force of 9.7 N, 90 a run.  The
    header of every file says which was used.

Mark model (the same for the calibration and for the runs)
    true area       A(F) = A_REF (F / F_REF)^(2/3)     A_REF = 1 mm^2, F_REF = 10 N
                    (Hertz-like: the contact radius grows as F^(1/3))
    true darkness   D(F) = 1 - exp(-F / F_DARK)         F_DARK = 40 N (saturates)
    measured area      = A(F) (1 + 0.06 e1),   e1 ~ N(0, 1)  (6 % relative scatter)
    measured darkness  = D(F) + 0.003 e2,      e2 ~ N(0, 1)
    detection: a mark whose measured area is below the smallest mean area of
    the area calibration is not recorded (the image analysis keeps no mark
    fainter than its faintest calibration mark); the number dropped is
    written in each run's header.

Calibration
    One bead pressed at the known loads ``CALIBRATION_LOADS`` (N), three
    repeats each, measured with the mark model above: ``calibration_area.csv``
    (area in mm^2, force in N) and ``calibration_darkness.csv``.

Outputs (in ``granstat/data/carbon_paper/``)
    ``marks_run{1,2,3}.csv`` (x in m, area in mm^2, darkness), a
    ``marks_run{k}.csv.meta.toml`` sidecar for each, the two calibration
    tables and ``true_forces.csv`` (run, x, the force the marks were made
    from) so that a reader can check the conversion.

Run: ``python tools/make_carbon_paper_example.py [--forces dem|qmodel]``
(about 4 minutes with the DEM on one core).
"""

from __future__ import annotations

import argparse
import pathlib
import warnings

import numpy as np

A_REF = 1.0  # mm^2 at F_REF
F_REF = 10.0  # N
F_DARK = 40.0  # N
AREA_SCATTER = 0.06
DARKNESS_SCATTER = 0.003
CALIBRATION_LOADS = [0.5, 1, 2, 3, 5, 7, 10, 15, 20, 30, 40, 50, 60, 80]  # N
REPEATS = 3
SEEDS = (1, 2, 3)
LOAD = 800.0  # N on the piston
WIDTH_DIAMETERS = 100
OUT = pathlib.Path(__file__).resolve().parents[1] / "granstat" / "data" / "carbon_paper"


def true_area(force):
    return A_REF * (np.asarray(force) / F_REF) ** (2.0 / 3.0)


def true_darkness(force):
    return 1.0 - np.exp(-np.asarray(force) / F_DARK)


def measure(force, rng):
    """Measured (area mm^2, darkness) of marks made by ``force`` (N)."""
    force = np.asarray(force, dtype=float)
    area = true_area(force) * (1.0 + AREA_SCATTER * rng.standard_normal(force.shape))
    darkness = true_darkness(force) + DARKNESS_SCATTER * rng.standard_normal(force.shape)
    return np.maximum(area, 0.0), darkness


def dem_runs():
    import granstat as gs

    runs = []
    for seed in SEEDS:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            ds = gs.open_source("dem", material="steel", loads=[LOAD], seed=seed, width_diameters=WIDTH_DIAMETERS).read()
        k = ds.granstat.n_snapshots - 1
        sl = ds.granstat.contact_slice(k)
        bottom = (ds["particle_i"].values[sl] == -1) | (ds["particle_j"].values[sl] == -1)
        runs.append((ds["normal_force"].values[sl][bottom], ds["contact_x"].values[sl][bottom]))
        print(f"seed {seed}: {bottom.sum()} bottom contacts, mean {runs[-1][0].mean():.3f} N")
    how = (
        f"bottom-wall contact forces of granstat's DEM (gs.open_source('dem', material='steel', "
        f"loads=[{LOAD}], seed=SEED, width_diameters={WIDTH_DIAMETERS}), granstat {gs.__version__})"
    )
    return runs, how


def qmodel_runs(rng):
    runs = [(rng.gamma(3.0, 1.0 / 3.0, 90) * 9.7, rng.uniform(0.0, 1.0, 90)) for _ in SEEDS]
    how = "q-model k = 3 draws, P(f) = 27/2 f^2 exp(-3 f), times 9.7 N (NOT a simulation; DEM fallback)"
    return runs, how


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--forces", choices=("dem", "qmodel"), default="dem")
    args = parser.parse_args()
    rng = np.random.default_rng(2003)
    runs, how = dem_runs() if args.forces == "dem" else qmodel_runs(np.random.default_rng(5))
    OUT.mkdir(parents=True, exist_ok=True)
    banner = "# SYNTHETIC data (not measured), made by tools/make_carbon_paper_example.py"
    model = (
        f"# mark model: area = {A_REF} mm2 * (F / {F_REF} N)^(2/3) * (1 + {AREA_SCATTER} N(0,1)); "
        f"darkness = 1 - exp(-F / {F_DARK} N) + {DARKNESS_SCATTER} N(0,1)"
    )

    loads = np.repeat(np.asarray(CALIBRATION_LOADS, dtype=float), REPEATS)
    cal_area, cal_dark = measure(loads, rng)
    for name, values, label in (("area", cal_area, "area_mm2"), ("darkness", cal_dark, "darkness")):
        lines = [banner, f"# single-bead calibration: one bead pressed at known loads, {REPEATS} repeats a load", model,
                 f"{label},force"]
        lines += [f"{m:.5f},{f:g}" for m, f in zip(values, loads)]
        (OUT / f"calibration_{name}.csv").write_text("\n".join(lines) + "\n")
    threshold = min(np.mean(cal_area[loads == f]) for f in CALIBRATION_LOADS)

    truth = ["# SYNTHETIC: the forces the marks of marks_run*.csv were made from (recorded marks only)",
             f"# forces: {how}", "run,x,normal_force"]
    for k, (force, x) in enumerate(runs, start=1):
        area, darkness = measure(force, rng)
        kept = area >= threshold
        lines = [
            banner,
            f"# run {k} of 3, load {LOAD:g} N on the piston; forces: {how}" + (f", seed {SEEDS[k - 1]}" if args.forces == "dem" else ""),
            model,
            f"# detection: marks with area below {threshold:.5f} mm2 (the smallest calibration mean) are not recorded: "
            f"{int((~kept).sum())} of {force.size} contacts dropped",
            "# columns: x (m) position of the mark, area_mm2 (mm2), darkness (1)",
            "x,area_mm2,darkness",
        ]
        lines += [f"{a:.5f},{m:.5f},{d:.5f}" for a, m, d in zip(x[kept], area[kept], darkness[kept])]
        (OUT / f"marks_run{k}.csv").write_text("\n".join(lines) + "\n")
        truth += [f"run{k},{a:.5f},{f:.6f}" for a, f in zip(x[kept], force[kept])]
        meta = [
            "# SYNTHETIC run metadata (tools/make_carbon_paper_example.py): keys documented in docs/sources_csv.md",
            'material = "steel"',
            'bead_diameter = "10 mm"',
            f'applied_load = "{LOAD:g} N"',
            f'container = "2D DEM box, {WIDTH_DIAMETERS} bead diameters wide (synthetic)"' if args.forces == "dem"
            else 'container = "none: forces drawn from the q-model (synthetic)"',
            "synthetic = true",
            f'force_origin = "{how}"',
        ]
        if args.forces == "dem":
            meta.append(f"dem_seed = {SEEDS[k - 1]}")
        (OUT / f"marks_run{k}.csv.meta.toml").write_text("\n".join(meta) + "\n")
        print(f"run {k}: {kept.sum()} marks, {int((~kept).sum())} below detection, max area {area.max():.4f} mm2")
    (OUT / "true_forces.csv").write_text("\n".join(truth) + "\n")
    print(f"wrote {OUT}")


if __name__ == "__main__":
    main()
