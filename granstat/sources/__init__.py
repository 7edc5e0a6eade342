"""Sources of contact forces: the :class:`ForceSource` and :class:`SteppedSource` bases and the entry-point registry."""

from granstat.sources.base import ForceSource, SteppedSource
from granstat.sources.ids import integer_ids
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

__all__ = ["ForceSource", "SteppedSource", "integer_ids", "reading", "available", "broken", "get_source", "guess_source",
           "load", "open_source", "refresh"]
