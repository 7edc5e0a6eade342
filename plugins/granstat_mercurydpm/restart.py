"""The ``.restart`` file of MercuryDPM, every version: the state of a run at one time.

Three layouts, told apart by the first line (``DPMBase::read``):

* the keyword format, first line ``MercuryDPM <version> name <name> ...``
  (version 1.0 and 0.14; the older ``restart_version 1.0`` spelling too):
  the box, time, dimensions and gravity, ``Species``, ``Walls``,
  ``Boundaries``, ``Particles`` (``BaseParticle id k indSpecies s position x y
  z ... radius r invMass 1/m ...``) and ``Interactions`` (``<Type>Interaction
  particleIds P I ... contactPoint cx cy cz force fx fy fz ...`` or
  ``particleWallIds P W ...``; ``force`` acts on ``P``).  Every object is a
  line of keywords and values, read by keyword, so fields a later version
  adds are passed over;
* ``restart_version 3`` (Mercury before 2014, ``DPMBase::readOld``): a header
  of ``name``, ``xmin .. zmax``, ``dt``, ``t``, ``dim``, ``gravity``, ...;
  ``Species`` lines (``k <stiffness> disp ... rho ...``), ``Walls``
  (``InfiniteWall normal nx ny nz position p``, ``FiniteWall numFiniteWalls
  ...``), ``Boundaries`` (``PeriodicBoundary normal ... shift sx sy sz``) and
  ``Particles`` (``x y z vx vy vz r ex ey ez wx wy wz invMass invInertia
  nContacts [12 numbers per contact] indSpecies``, after the particle's type
  words).  It stores no interactions: their forces are in the ``.fstat``
  written with it.

:func:`read_restart` returns a :class:`Restart`; errors name the file and line.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from granstat.errors import InputError
from granstat.sources import reading
from granstat.sources.ids import ID_LIMIT, integer_ids
from granstat.sources.rows import is_number

__all__ = ["Restart", "read_restart", "restart_version", "periodic_axes_of"]

SECTIONS = ("Species", "Walls", "Boundaries", "Particles", "Interactions")


@dataclass
class Restart:
    """What a restart file holds (arrays in the file's units; ids as written)."""

    file: str
    version: str
    name: str
    time: float
    dimension: int
    box_min: np.ndarray
    box_max: np.ndarray
    gravity: np.ndarray
    species: list = field(default_factory=list)
    walls: list = field(default_factory=list)  # dicts: id, type, force (3) or None, normal (3) or None
    periodic_shifts: list = field(default_factory=list)
    #: the periodic axes: (axis 0-2, lower bound, upper bound) of each axis-aligned periodic boundary
    periodic_axes: list = field(default_factory=list)
    particle_id: np.ndarray = None
    position: np.ndarray = None
    velocity: np.ndarray = None
    radius: np.ndarray = None
    inverse_mass: np.ndarray = None
    particle_species: np.ndarray = None
    #: interactions (keyword format only): the first id, the partner (particle or wall id), a wall flag,
    #: contact point and force on the first, and the interaction's type
    first: np.ndarray = None
    partner: np.ndarray = None
    with_wall: np.ndarray = None
    contact_point: np.ndarray = None
    force: np.ndarray = None
    interaction_types: list = field(default_factory=list)

    @property
    def stores_interactions(self) -> bool:
        return self.first is not None


def restart_version(first_line: str) -> str | None:
    """The restart version a first line announces (``"1.0"``, ``"0.14"``, ``"3"``), or None."""
    words = first_line.split()
    if len(words) >= 2 and words[0] in ("MercuryDPM", "restart_version"):
        return words[1]
    return None


def _values(words, key, count, file, line, *, required=True):
    """The ``count`` numbers after keyword ``key`` in a line's words."""
    try:
        at = words.index(key)
    except ValueError:
        if not required:
            return None
        raise InputError(f"no {key!r} on this line", file=file, line=line) from None
    chunk = words[at + 1:at + 1 + count]
    try:
        values = [float(w) for w in chunk]
    except ValueError:
        bad = next(w for w in chunk if not is_number(w))
        raise InputError(f"{key} {' '.join(chunk)}: {bad!r} is not a number", file=file, line=line,
                         column=words.index(bad, at) + 1) from None
    if len(values) < count:
        raise InputError(f"{key} needs {count} numbers, the line ends after {len(values)} (a file cut short?)",
                         file=file, line=line)
    return values


def _whole(value: float, key: str, file: str, line: int | None) -> int:
    """A number of the file that must be whole (an id, a count, a species), as an int; else the InputError.

    Called for each particle and interaction line: the common case is tested in Python (0.2 us, not the
    10 us of an array), and :func:`integer_ids` words the refusal."""
    if abs(value) < ID_LIMIT and value == int(value):  # NaN fails the first test
        return int(value)
    return int(integer_ids(np.array([value]), key, file=file, lines=None if line is None else [line],
                           what=f"a valid {key}")[0])  # the same test: it raises, naming the value


def read_restart(path: str) -> Restart:
    """Read a MercuryDPM restart file of any version (see the module docstring)."""
    with reading(path) as where:
        with open(path, encoding="utf-8") as handle:
            lines = handle.read().splitlines()
        where.line = None
    if not lines:
        raise InputError("the file is empty", file=path)
    version = restart_version(lines[0])
    if version is None:
        raise InputError("not a MercuryDPM restart file: the first word is neither 'MercuryDPM' nor "
                         "'restart_version'", file=path, line=1)
    if version == "3":
        return _read_version3(path, lines)
    if version in ("1", "2") or not is_number(version):
        raise InputError(f"restart version {version} is not one granstat reads (3, 0.14 and 1.0 are)",
                         file=path, line=1)
    return _read_keywords(path, lines, version)


def _section_starts(path, lines, first) -> dict[str, tuple[int, int]]:
    """The line index and count of each section header (``Walls 6``) from line ``first`` on."""
    found = {}
    for index in range(first, len(lines)):
        words = lines[index].split()
        if len(words) == 2 and words[0] in SECTIONS and words[0] not in found:
            try:
                count = int(words[1])
            except ValueError:
                raise InputError(f"{words[0]} must be followed by a count, not {words[1]!r}", file=path,
                                 line=index + 1) from None
            if count < 0:
                raise InputError(f"{words[0]} {words[1]}: a section's count cannot be negative", file=path,
                                 line=index + 1)
            found[words[0]] = (index, count)
    return found


def _block(path, lines, sections, name, *, until=None):
    """The lines of section ``name``: its count's lines (Species: up to the next section)."""
    if name not in sections:
        return []
    index, count = sections[name]
    if until is not None:
        later = [i for n, (i, _) in sections.items() if i > index]
        stop = min(later) if later else len(lines)
        return [(k + 1, lines[k]) for k in range(index + 1, stop)]
    if index + count >= len(lines) + 0 and index + count > len(lines) - 1:
        raise InputError(f"{name} {count}: the file ends after {len(lines) - index - 1} of them (a file cut "
                         f"short?)", file=path, line=len(lines))
    block = [(k + 1, lines[k]) for k in range(index + 1, index + 1 + count)]
    after = index + 1 + count
    words = lines[after].split() if after < len(lines) else []
    if words and words[0] not in SECTIONS:  # the line after the count's lines is one more of them: never skipped
        kinds = {text.split()[0] for _, text in block if text.split()}
        if words[0] in kinds or _SECTION_LINE[name](words):
            raise InputError(f"{name} {count}, but line {after + 1} is one more of them (a wrong count, or lines "
                             f"added)", file=path, line=after + 1)
    return block


#: Whether the words of a line are a line of each counted section (a wall, a boundary, a particle, an interaction).
_SECTION_LINE = {
    "Walls": lambda words: "Wall" in words[0],
    "Boundaries": lambda words: "Boundary" in words[0],
    "Particles": lambda words: "position" in words and "radius" in words,
    "Interactions": lambda words: "particleIds" in words or "particleWallIds" in words,
}


def _header(path, lines) -> tuple[dict, int]:
    """Keyword -> values of the lines before the first section (keyword format)."""
    values: dict[str, list[str]] = {}
    for index, text in enumerate(lines):
        words = text.split()
        if words and words[0] in SECTIONS:
            return values, index
        key = None
        for word in words:
            if is_number(word) and key is not None:
                values[key].append(word)
            else:
                key = word
                values.setdefault(key, [])
    raise InputError("no Species, Walls or Particles in the file (a file cut short?)", file=path, line=len(lines))


def _read_keywords(path, lines, version) -> Restart:
    head, first = _header(path, lines)

    def number(key, count=1):
        words = head.get(key)
        if words is None or len(words) < count:
            raise InputError(f"the header has no {key!r}", file=path)
        return [float(w) for w in words[:count]]

    name_words = lines[0].split()
    name = name_words[name_words.index("name") + 1] if "name" in name_words[:-1] else ""
    box_min = np.array([number("xMin")[0], number("yMin")[0], number("zMin")[0]])
    box_max = np.array([number("xMax")[0], number("yMax")[0], number("zMax")[0]])
    dimension = _whole(number("systemDimensions")[0], "systemDimensions", path, None)
    gravity = np.array(number("gravity", 3))
    time = number("time")[0]
    sections = _section_starts(path, lines, first)
    for needed in ("Walls", "Particles"):
        if needed not in sections:
            raise InputError(f"no {needed!r} section (a file cut short?)", file=path, line=len(lines))
    restart = Restart(path, version, name, time, dimension, box_min, box_max, gravity)
    for line_no, text in _block(path, lines, sections, "Species", until=True):
        words = text.split()
        if words:
            restart.species.append({"type": words[0], **_keyword_numbers(words[1:])})
    for line_no, text in _block(path, lines, sections, "Walls"):
        words = text.split()
        if not words:
            raise InputError("an empty line among the walls", file=path, line=line_no)
        wall_id = _values(words, "id", 1, path, line_no)[0]
        force = _values(words, "force", 3, path, line_no, required=False)
        restart.walls.append({"id": _whole(wall_id, "id", path, line_no), "type": words[0], "force": force,
                              "line": line_no})
    restart.periodic_shifts, restart.periodic_axes = _periodic_boundaries(path, lines, sections)
    rows = _block(path, lines, sections, "Particles")
    n = len(rows)
    ids = np.empty(n, dtype=np.int64)
    position = np.empty((n, 3))
    velocity = np.full((n, 3), np.nan)
    radius = np.empty(n)
    inverse_mass = np.full(n, np.nan)
    species = np.zeros(n, dtype=np.int64)
    for k, (line_no, text) in enumerate(rows):
        words = text.split()
        ids[k] = _whole(_values(words, "id", 1, path, line_no)[0], "id", path, line_no)
        position[k] = _values(words, "position", 3, path, line_no)
        radius[k] = _values(words, "radius", 1, path, line_no)[0]
        moving = _values(words, "velocity", 3, path, line_no, required=False)
        if moving is not None:
            velocity[k] = moving
        inverse = _values(words, "invMass", 1, path, line_no, required=False)
        if inverse is not None:
            inverse_mass[k] = inverse[0]
        kind = _values(words, "indSpecies", 1, path, line_no, required=False)
        species[k] = _whole(kind[0], "indSpecies", path, line_no) if kind is not None else 0
    order = np.argsort(ids, kind="stable")
    twice = np.flatnonzero(np.diff(ids[order]) == 0)
    if twice.size:
        first, again = int(order[twice[0]]), int(order[twice[0] + 1])
        raise InputError(f"particle id {int(ids[again])} is written twice (first on line {rows[first][0]})",
                         file=path, line=rows[again][0], column="id")
    restart.particle_id, restart.position, restart.velocity = ids, position, velocity
    restart.radius, restart.inverse_mass, restart.particle_species = radius, inverse_mass, species
    rows = _block(path, lines, sections, "Interactions")
    m = len(rows)
    first_ids = np.empty(m, dtype=np.int64)
    partner = np.empty(m, dtype=np.int64)
    with_wall = np.zeros(m, dtype=bool)
    contact = np.empty((m, 3))
    force = np.empty((m, 3))
    for k, (line_no, text) in enumerate(rows):
        words = text.split()
        if "particleWallIds" in words:
            pair = _values(words, "particleWallIds", 2, path, line_no)
            with_wall[k] = True
        elif "particleIds" in words:
            pair = _values(words, "particleIds", 2, path, line_no)
        else:
            raise InputError("an interaction line has particleIds or particleWallIds", file=path, line=line_no)
        key = "particleWallIds" if with_wall[k] else "particleIds"
        first_ids[k], partner[k] = _whole(pair[0], key, path, line_no), _whole(pair[1], key, path, line_no)
        contact[k] = _values(words, "contactPoint", 3, path, line_no)
        force[k] = _values(words, "force", 3, path, line_no)
        restart.interaction_types.append(words[0])
    if "Interactions" in sections:
        restart.first, restart.partner, restart.with_wall = first_ids, partner, with_wall
        restart.contact_point, restart.force = contact, force
    return restart


def _periodic_boundaries(path, lines, sections) -> tuple[list, list]:
    """The shift vectors of the periodic boundaries (``PeriodicBoundary ... shift sx sy sz``) and their axes.

    An axis-aligned boundary (its shift along one axis) makes that axis
    periodic, from ``distanceLeft`` (keyword format; ``position_left`` in
    version 3) to ``distanceRight`` (``position_right``), else from the box's
    lower bound over the shift's length.  A boundary at an angle (an
    ``AngledPeriodicBoundary``) is recorded by its shift only.
    """
    shifts, axes = [], []
    for line_no, text in _block(path, lines, sections, "Boundaries"):
        words = text.split()
        if not words or "Periodic" not in words[0]:
            continue
        shift = _values(words, "shift", 3, path, line_no, required=False)
        if shift is None:
            continue
        shifts.append(shift)
        along = [a for a in range(3) if shift[a] != 0]
        if len(along) != 1:
            continue
        left = right = None
        for left_key, right_key in (("distanceLeft", "distanceRight"), ("position_left", "position_right")):
            found = _values(words, left_key, 1, path, line_no, required=False)
            if found is not None:
                left = found[0]
                other = _values(words, right_key, 1, path, line_no, required=False)
                right = other[0] if other is not None else None
                break
        axes.append((along[0], left, right if right is not None else
                     (None if left is None else left + abs(shift[along[0]]))))
    return shifts, axes


def periodic_axes_of(path: str) -> list | None:
    """The periodic axes (as :attr:`Restart.periodic_axes`) of a restart, reading only its header and
    ``Boundaries``; None when ``path`` is not a restart that can be read."""
    lines = []
    try:
        with open(path, encoding="utf-8") as handle:
            for text in handle:
                if text.startswith("Particles"):
                    break
                lines.append(text.rstrip("\n"))
    except (OSError, UnicodeDecodeError):
        return None
    if not lines or restart_version(lines[0]) is None:
        return None
    try:
        sections = _section_starts(path, lines, 1)
        return _periodic_boundaries(path, lines, sections)[1]
    except InputError:
        return None


def _keyword_numbers(words) -> dict:
    """``key value key value ...`` -> {key: number or list of numbers} (words that are not numbers are keys)."""
    out: dict = {}
    key = None
    for word in words:
        if is_number(word) and key is not None:
            out.setdefault(key, []).append(float(word))
        else:
            key = word
    return {k: (v[0] if len(v) == 1 else v) for k, v in out.items()}


def _read_version3(path, lines) -> Restart:
    sections = _section_starts(path, lines, 1)
    if "Particles" not in sections:
        raise InputError("no 'Particles' section (a file cut short?)", file=path, line=len(lines))
    first = min(index for index, _ in sections.values())
    head = _keyword_numbers(" ".join(lines[:first]).split()[2:])

    def number(key, count=1):
        value = head.get(key)
        values = value if isinstance(value, list) else [value]
        if value is None or len(values) < count:
            raise InputError(f"the header has no {key!r}", file=path)
        return values[:count] if count > 1 else values[0]

    name_words = " ".join(lines[:first]).split()
    name = name_words[name_words.index("name") + 1] if "name" in name_words else ""
    restart = Restart(path, "3", name, number("t"), _whole(number("dim"), "dim", path, None),
                      np.array([number("xmin"), number("ymin"), number("zmin")]),
                      np.array([number("xmax"), number("ymax"), number("zmax")]),
                      np.array(number("gravity", 3)))
    for line_no, text in _block(path, lines, sections, "Species", until=True):
        words = text.split()
        if words:
            restart.species.append({"type": "LinearViscoelasticSpecies (restart version 3)",
                                    **_keyword_numbers(words)})
    for line_no, text in _block(path, lines, sections, "Walls"):
        words = text.split()
        restart.walls.append({"id": len(restart.walls), "type": words[0] if words else "", "force": None,
                              "line": line_no})
    restart.periodic_shifts, restart.periodic_axes = _periodic_boundaries(path, lines, sections)
    rows = _block(path, lines, sections, "Particles")
    n = len(rows)
    position = np.empty((n, 3))
    velocity = np.empty((n, 3))
    radius = np.empty(n)
    inverse_mass = np.empty(n)
    species = np.zeros(n, dtype=np.int64)
    for k, (line_no, text) in enumerate(rows):
        words = text.split()
        skip = 0
        while skip < len(words) and not is_number(words[skip]):
            skip += 1  # the particle's type words (TSP BP)
        try:
            numbers = [float(w) for w in words[skip:]]
        except ValueError:
            bad = next(w for w in words[skip:] if not is_number(w))
            raise InputError(f"{bad!r} is not a number in a particle line", file=path, line=line_no,
                             column=words.index(bad, skip) + 1) from None
        if len(numbers) < 16:
            raise InputError(f"a version-3 particle line has at least 16 numbers (x y z vx vy vz r ex ey ez wx wy "
                             f"wz invMass invInertia nContacts), this one {len(numbers)}", file=path, line=line_no)
        contacts = _whole(numbers[15], "nContacts", path, line_no)
        if len(numbers) < 17 + 12 * contacts:
            raise InputError(f"a particle line with {contacts} contacts has {17 + 12 * contacts} numbers, this "
                             f"one {len(numbers)}", file=path, line=line_no)
        position[k], velocity[k], radius[k] = numbers[0:3], numbers[3:6], numbers[6]
        inverse_mass[k] = numbers[13]
        species[k] = _whole(numbers[16 + 12 * contacts], "indSpecies", path, line_no)
    restart.particle_id = np.arange(n, dtype=np.int64)  # old files number particles by their order
    restart.position, restart.velocity, restart.radius = position, velocity, radius
    restart.inverse_mass, restart.particle_species = inverse_mass, species
    return restart
