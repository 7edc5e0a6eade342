"""The files a ``csv`` source reads: paths and glob patterns expanded, and the run label of each file."""

from __future__ import annotations

import glob
import os

from granstat.errors import InputError

__all__ = ["expand_paths", "file_labels"]


def expand_paths(paths) -> list[str]:
    """The existing files of each path or glob pattern, in order (a pattern's matches sorted by name).

    A pattern that matches no file, a path that does not exist, and the same
    file given twice (its contacts would count twice) are refused.
    """
    files: list[str] = []
    for path in paths:
        if os.path.exists(path):
            files.append(path)
        elif glob.has_magic(path):
            matches = sorted(p for p in glob.glob(path) if os.path.isfile(p))
            if not matches:
                raise InputError("no file matches the pattern", file=path)
            files.extend(matches)
        else:
            raise InputError("no such file", file=path)
    real = [os.path.realpath(p) for p in files]
    for i, p in enumerate(real):
        if p in real[:i]:
            raise InputError("the same file is given twice (its contacts would count twice)", file=files[i])
    return files


def file_labels(files: list[str]) -> list[str]:
    """Run labels of files: the base name without its extension(s); the path if names repeat."""

    def stem(path):
        name = os.path.basename(path)
        if name.endswith(".gz"):
            name = name[:-3]
        return os.path.splitext(name)[0]

    stems = [stem(p) for p in files]
    if len(set(stems)) == len(stems):
        return stems
    return [os.path.splitext(p)[0] for p in files]
