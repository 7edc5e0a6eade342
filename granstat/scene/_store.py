"""The step cache in the output folder: input hashes, manifests, atomic writes.

A step is *fresh* when its manifest ``DIR/.granstat/steps/<step>.json`` holds
the hash of its current inputs and every output it recorded is still there
with the size, the modification time and the content (SHA-256) it had when
the step finished.  The content hash is what catches a file damaged or edited
in place with its size and timestamp kept: such a step is computed again,
with a :class:`~granstat.GranstatWarning` naming the file (the cost of
hashing: ``docs/benchmarks/scene_cache.md``).  The
manifest is removed before a step starts and written only after all of its
outputs are complete (each written to a temporary file and renamed), so an
interrupted step is never mistaken for a finished one.
"""

from __future__ import annotations

import contextlib
import dataclasses
import glob
import hashlib
import json
import math
import os
import time
import warnings
from typing import Any

from granstat._output import atomic_output
from granstat._version import __version__
from granstat.provenance import platform_info
from granstat.errors import GranstatWarning, OutputError

__all__ = ["Step", "digest", "file_digest", "content_hash", "environment_error", "atomic_path", "Store", "META_DIR"]

META_DIR = ".granstat"


@dataclasses.dataclass
class Step:
    """One unit of work: its id, kind, upstream steps, parameters and outputs.

    ``params`` are JSON-able and enter the hash; ``context`` carries what the
    step needs but is not hashed as such (the source class: its name and
    qualified name are in ``params``).  ``outputs`` are paths relative to the
    output folder.
    """
    id: str
    kind: str
    deps: tuple[str, ...]
    params: dict[str, Any]
    outputs: tuple[str, ...]
    context: dict[str, Any] = dataclasses.field(default_factory=dict)
    hash_params: dict[str, Any] | None = None  # what enters the hash instead of params, if given
    hash: str = ""


def _canonical(value):
    if isinstance(value, dict):
        return {str(k): _canonical(v) for k, v in sorted(value.items(), key=lambda kv: str(kv[0]))}
    if isinstance(value, (list, tuple)):
        return [_canonical(v) for v in value]
    if isinstance(value, float):
        if math.isnan(value) or math.isinf(value):
            return {"float": repr(value)}
        return value
    if value is None or isinstance(value, (str, int, bool)):
        return value
    if hasattr(value, "item") and callable(value.item):  # numpy scalars
        return _canonical(value.item())
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return {"repr": repr(value)}  # TOML dates and times


def digest(value) -> str:
    """SHA-256 of the canonical JSON form of ``value`` (keys sorted, floats exact)."""
    text = json.dumps(_canonical(value), sort_keys=True, separators=(",", ":"), ensure_ascii=True)
    return hashlib.sha256(text.encode()).hexdigest()


def file_digest(path: str) -> dict[str, str]:
    """SHA-256 of the contents of ``path`` (every match, for a glob pattern): path -> hex."""
    paths = sorted(glob.glob(path)) if glob.has_magic(path) else [path]
    result = {}
    for item in paths:
        if not os.path.isfile(item):
            result[item] = "missing"
            continue
        result[item] = content_hash(item)
    return result


def content_hash(path: str) -> str:
    """SHA-256 of the bytes of ``path`` (hex), read in 1 MiB blocks."""
    sha = hashlib.sha256()
    with open(path, "rb") as handle:
        for block in iter(lambda: handle.read(1 << 20), b""):
            sha.update(block)
    return sha.hexdigest()


def environment_error(error: OSError, path: str, what: str):
    """An :class:`~granstat.errors.OutputError` (exit status 1) for a failure of the file system at ``path``.

    A read-only folder, a path that is a file where a folder is needed, a
    permission refused: ``what`` happened, and why, in one line.
    """
    reason = error.strerror or str(error)
    if isinstance(error, (NotADirectoryError, FileExistsError)) or error.errno in (20, 17):
        reason = f"{reason} (a file is in the way of a folder)"
    return OutputError(f"{what}: {reason}", file=getattr(error, "filename", None) or path)


@contextlib.contextmanager
def atomic_path(path: str):
    """Yield a temporary path next to ``path`` (same extension); renamed over ``path`` on success.

    :func:`granstat._output.atomic_output` with the folder created: the scene's
    own output tree.
    """
    with atomic_output(path, parameter=None, makedirs=True) as tmp:
        yield tmp


class Store:
    """Manifests of finished steps under ``root/.granstat/steps``."""
    def __init__(self, root: str) -> None:
        self.root = os.path.abspath(root)
        self.meta = os.path.join(self.root, META_DIR, "steps")

    def path(self, relative: str) -> str:
        return os.path.join(self.root, relative)

    def manifest_path(self, step_id: str) -> str:
        return os.path.join(self.meta, step_id.replace("/", "__") + ".json")

    def manifest(self, step_id: str) -> dict | None:
        try:
            with open(self.manifest_path(step_id), encoding="utf-8") as handle:
                return json.load(handle)
        except (OSError, ValueError):
            return None

    def is_fresh(self, step: Step) -> bool:
        """Whether ``step``'s recorded outputs are current: same input hash, and every output unchanged.

        An output whose content hash differs from the one recorded (a file
        damaged or edited in place) makes the step stale, with a warning.
        """
        manifest = self.manifest(step.id)
        if not manifest or manifest.get("hash") != step.hash:
            return False
        recorded = manifest.get("outputs", {})
        if not isinstance(recorded, dict) or set(recorded) != set(step.outputs):
            return False
        for relative, info in recorded.items():
            path = self.path(relative)
            try:
                stat = os.stat(path)
            except OSError:
                return False
            if not isinstance(info, dict) or stat.st_size != info.get("size") or stat.st_mtime_ns != info.get("mtime_ns"):
                return False
            if not info.get("sha256"):  # a manifest of an older granstat: no content to compare with
                return False
            if content_hash(path) != info.get("sha256"):
                warnings.warn(f"{path}: the cached output of step {step.id} changed since it was written "
                              f"(its content hash differs, its size and time do not): computing it again",
                              GranstatWarning, stacklevel=2)
                return False
        return True

    def forget(self, step_id: str) -> None:
        try:
            os.unlink(self.manifest_path(step_id))
        except FileNotFoundError:
            pass
        except OSError as error:
            raise environment_error(error, self.manifest_path(step_id), "cannot update the scene's cache") from None

    def record(self, step: Step, seconds: float) -> None:
        outputs = {}
        for relative in step.outputs:
            path = self.path(relative)
            stat = os.stat(path)
            outputs[relative] = {"size": stat.st_size, "mtime_ns": stat.st_mtime_ns, "sha256": content_hash(path)}
        manifest = {
            "step": step.id,
            "kind": step.kind,
            "hash": step.hash,
            "deps": list(step.deps),
            "params": step.params,
            "outputs": outputs,
            "granstat_version": __version__,
            "platform": platform_info(),
            "finished": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
            "seconds": round(seconds, 3),
        }
        try:
            os.makedirs(self.meta, exist_ok=True)
        except OSError as error:
            raise environment_error(error, self.meta, "cannot create the scene's cache folder") from None
        target = self.manifest_path(step.id)
        with atomic_path(target) as tmp:
            with open(tmp, "w", encoding="utf-8") as handle:
                json.dump(manifest, handle, indent=1, sort_keys=True, default=repr)
