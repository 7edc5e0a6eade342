"""``granstat run``: a whole study from a scene file (:func:`granstat.scene.run_scene`)."""

from __future__ import annotations

from granstat.cli.arguments import add_progress_argument, show_progress
from granstat.scene import run_scene

__all__ = ["add_run_command"]


def _cmd_run(args) -> int:
    run_scene(args.scene, scheduler=args.scheduler, workers=args.workers, force=args.force, dry_run=args.dry_run,
              results=args.results, progress=show_progress(args))
    return 0


def add_run_command(sub) -> None:
    """``granstat run SCENE.toml [--scheduler ADDRESS] [--workers N] [--force] [--dry-run]``."""
    p = sub.add_parser("run", help="run a scene file: a whole study, cached step by step",
                       description="Run the study a scene file describes (docs/scenes.md): compute the steps "
                       "whose inputs changed, skip the rest, print what was computed and skipped.")
    p.add_argument("scene", help="the scene file (TOML)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="'serial', 'local' (a dask LocalCluster) or a dask scheduler address (tcp://host:8786); "
                   "default: the scene's [run] scheduler, else a LocalCluster for a sweep with work to do")
    p.add_argument("--workers", type=int, help="workers of the LocalCluster (default: CPU count, one per member at most)")
    p.add_argument("--force", action="store_true", help="recompute every step")
    p.add_argument("--dry-run", action="store_true", help="only print what would be computed")
    p.add_argument("--results", metavar="DIR",
                   help="write the results into DIR (default: the scene's [output] dir, relative to the scene file)")
    add_progress_argument(p)
    p.set_defaults(func=_cmd_run)
