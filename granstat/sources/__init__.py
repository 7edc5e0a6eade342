"""Sources of contact forces: the :class:`ForceSource` base and the entry-point registry."""

from granstat.sources.base import ForceSource
from granstat.sources.reading import reading
from granstat.sources.registry import (
    available,
    broken,
    get_source,
    guess_source,
    load,
    open_source,
    refresh,
)

__all__ = ["ForceSource", "reading", "available", "broken", "get_source", "guess_source", "load", "open_source", "refresh"]
