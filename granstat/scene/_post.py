"""Post-processing steps of a scene: scripts that turn its results into derived documents.

A scene's ``[[post]]`` tables name scripts that ``granstat run`` runs after
every other step of the scene, with the Python that runs granstat
(``sys.executable``), so that one command regenerates the tables and figures
a study's write-up includes::

    [[post]]
    name = "tables"                          # step post/tables (default: the script's stem)
    script = "../../tools/paper_tables.py"   # relative to the scene file's folder
    args = ["{output}", "--out", "{scene_dir}/tables.md"]
    outputs = ["tables.md"]                  # what it writes, relative to the scene file's folder
    inputs = ["../../tools/common.py"]       # further files it reads (their contents enter the hash)

In ``args`` the placeholders ``{output}`` (the scene's output folder) and
``{scene_dir}`` (the scene file's folder) are replaced by absolute paths;
``{{`` and ``}}`` are literal braces.  The script runs in the scene file's
folder.

Each post step is a node of the scene's step graph (:func:`granstat.scene.plan`):
step ``post/<name>``, downstream of every other step.  Its hash covers the
script's contents, those of its ``inputs``, its arguments (as written, so
moving the project keeps the cache), its declared ``outputs`` and the hashes
of every step of the scene; it is computed again when that hash changed, when
a declared output is missing or was changed since (size or modification
time), or when any step of the scene is computed in the same run.  Otherwise
it is skipped ("up to date").

A post step fails when the script exits with a non-zero status or does not
write one of its declared ``outputs``.  The run still runs the other post
steps and keeps every result; each failure is printed with the end of the
script's stderr, and the run ends with :class:`PostStepFailed`.  The script's
stdout and stderr of the last run are kept in
``DIR/.granstat/post/<name>.log``.
"""

from __future__ import annotations

import dataclasses
import os
import string
import subprocess
import sys
from collections.abc import Callable

from granstat.errors import InputError
from granstat.scene._store import META_DIR, Step, atomic_path, file_digest

__all__ = ["PostSpec", "PostStepFailed", "POST_KEYS", "PLACEHOLDERS", "read_post", "post_steps", "relative_path",
           "run_post", "substitute"]

#: The keys of a ``[[post]]`` table.
POST_KEYS = ("name", "script", "args", "outputs", "inputs")
#: The placeholders of ``args``.
PLACEHOLDERS = ("output", "scene_dir")
#: Lines of a failed script's stderr that a run prints.
STDERR_LINES = 30


@dataclasses.dataclass(frozen=True)
class PostSpec:
    """One ``[[post]]`` table, validated: paths absolute, ``args`` as written (placeholders kept)."""

    name: str
    script: str
    args: tuple[str, ...] = ()
    outputs: tuple[str, ...] = ()
    inputs: tuple[str, ...] = ()
    line: int | None = None  # the line of the table's script key in the scene file


class PostStepFailed(InputError):
    """One or more post steps failed; every other step's results are kept.

    ``failures`` maps each failed step id to its message; ``summary`` is the
    run's :class:`~granstat.scene.RunSummary` (with ``failed`` set).
    """

    def __init__(self, message: str, *, failures: dict[str, str], summary=None, file=None, line=None) -> None:
        super().__init__(message, file=file, line=line)
        self.failures = dict(failures)
        self.summary = summary


def _strings(check_error, table: dict, path: tuple, key: str) -> list[str]:
    value = table.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, str) and v for v in value):
        raise check_error("must be a list of non-empty strings", path + (key,))
    return value


def substitute(arg: str, *, output: str, scene_dir: str) -> str:
    """``arg`` with ``{output}`` and ``{scene_dir}`` replaced (``{{``, ``}}``: literal braces)."""
    return arg.format(output=output, scene_dir=scene_dir)


def _check_placeholders(check_error, arg: str, path: tuple) -> None:
    try:
        fields = [field for _, field, _, _ in string.Formatter().parse(arg) if field is not None]
    except ValueError as error:
        raise check_error(f"{error} in {arg!r} (write {{{{ and }}}} for literal braces)", path) from None
    for field in fields:
        if field not in PLACEHOLDERS:
            raise check_error(f"unknown placeholder {{{field}}} in {arg!r}; the placeholders are "
                              f"{', '.join('{' + p + '}' for p in PLACEHOLDERS)}", path)


def read_post(entries, *, error: Callable[[str, tuple], InputError], base: str,
              line: Callable[[tuple], int | None] = lambda path: None) -> tuple[PostSpec, ...]:
    """Validate the ``[[post]]`` tables of a scene.

    Parameters
    ----------
    entries : list of dict
        The parsed ``post`` array of tables (``[]`` when the scene has none).
    error : callable
        ``error(message, key_path)`` -> an :class:`InputError` naming the scene file and line.
    base : str
        The scene file's folder: ``script``, ``outputs`` and ``inputs`` are relative to it.
    line : callable, optional
        ``line(key_path)`` -> the line of a key in the scene file (kept for the failure report).

    Returns
    -------
    tuple of PostSpec
    """
    if not isinstance(entries, list) or not all(isinstance(e, dict) for e in entries):
        raise error("must be an array of tables ([[post]])", ("post",))
    specs: list[PostSpec] = []
    names: set[str] = set()
    for index, table in enumerate(entries):
        path = ("post", index)
        for key in table:
            if key not in POST_KEYS:
                raise error(f"unknown key; the keys of [[post]] are: {', '.join(POST_KEYS)}", path + (key,))
        script = table.get("script")
        if not isinstance(script, str) or not script:
            raise error("missing key 'script' (a Python script, relative to the scene file)", path + ("script",))
        script = os.path.normpath(os.path.join(base, script))
        if not os.path.isfile(script):
            raise error(f"no such script {script}", path + ("script",))
        name = table.get("name", os.path.splitext(os.path.basename(script))[0])
        if not isinstance(name, str) or not name or "/" in name or name.startswith("."):
            raise error(f"must be a non-empty name without '/', got {name!r}", path + ("name",))
        if name in names:
            raise error(f"a second post step named {name!r}; give each [[post]] its own name", path + ("name",))
        names.add(name)
        args = _strings(error, table, path, "args")
        for arg in args:
            _check_placeholders(error, arg, path + ("args",))
        outputs = [os.path.normpath(os.path.join(base, p)) for p in _strings(error, table, path, "outputs")]
        inputs = [os.path.normpath(os.path.join(base, p)) for p in _strings(error, table, path, "inputs")]
        for item in inputs:
            if not os.path.isfile(item):
                raise error(f"no such input file {item}", path + ("inputs",))
        specs.append(PostSpec(name=name, script=script, args=tuple(args), outputs=tuple(outputs),
                              inputs=tuple(inputs), line=line(path + ("script",))))
    return tuple(specs)


def relative_path(path: str, base: str) -> str:
    """``path`` relative to ``base`` (as given, on another drive): how paths enter the step hashes."""
    try:
        return os.path.relpath(path, base)
    except ValueError:  # another drive
        return path


def post_steps(specs, *, root: str, base: str, upstream: list[Step]) -> list[Step]:
    """The steps ``post/<name>`` of ``specs``, each downstream of every step in ``upstream``.

    Outputs are given relative to the output folder ``root`` (they usually lie
    outside it: ``../../docs/tables.md``); ``params`` hold paths relative to
    the scene file's folder ``base``, so the hash does not depend on where the
    project lies.
    """
    deps = tuple(step.id for step in upstream)
    steps = []
    for spec in specs:
        params = {
            "name": spec.name,
            "script": relative_path(spec.script, base),
            "args": list(spec.args),
            "outputs": [relative_path(p, base) for p in spec.outputs],
        }
        contents = {relative_path(p, base): sha for item in (spec.script, *spec.inputs)
                    for p, sha in file_digest(item).items()}
        steps.append(Step(
            id=f"post/{spec.name}", kind="post", deps=deps, params=params,
            outputs=tuple(relative_path(p, root) for p in spec.outputs),
            context={"script": spec.script, "args": spec.args, "base": base,
                     "log": f"{META_DIR}/post/{spec.name}.log", "line": spec.line},
            hash_params={**params, "contents": contents},
        ))
    return steps


def run_post(step: Step, store) -> str:
    """Run the script of post step ``step`` with this Python; raise :class:`PostStepFailed` if it fails.

    Returns a note for the run's log (the number of declared outputs written).
    """
    context = step.context
    args = [substitute(a, output=store.root, scene_dir=context["base"]) for a in context["args"]]
    command = [sys.executable, context["script"], *args]
    # the script's output decoded as UTF-8 with undecodable bytes replaced: a script that prints Latin-1 or
    # binary never crashes the run
    completed = subprocess.run(command, cwd=context["base"], capture_output=True, text=True, encoding="utf-8",
                               errors="replace", stdin=subprocess.DEVNULL)
    log = store.path(context["log"])
    with atomic_path(log) as tmp:
        with open(tmp, "w", encoding="utf-8") as handle:
            handle.write(f"$ {' '.join(command)}\n(exit status {completed.returncode})\n\n--- stdout\n"
                         f"{completed.stdout}\n--- stderr\n{completed.stderr}")
    script = step.params["script"]
    if completed.returncode != 0:
        raise _failure(step, f"{script} exited with status {completed.returncode}", completed.stderr)
    missing = [relative for relative in step.outputs if not os.path.isfile(store.path(relative))]
    if missing:
        shown = ", ".join(os.path.normpath(store.path(m)) for m in missing)
        raise _failure(step, f"{script} did not write {shown}", completed.stderr)
    return f"{len(step.outputs)} output(s) written" if step.outputs else ""


def _failure(step: Step, message: str, stderr: str) -> PostStepFailed:
    tail = stderr.rstrip().splitlines()[-STDERR_LINES:]
    text = message + ("; its stderr ends:\n" + "\n".join("    " + line for line in tail) if tail else
                      "; it wrote nothing on stderr")
    return PostStepFailed(f"{step.id}: {text}", failures={step.id: text}, line=step.context.get("line"))
