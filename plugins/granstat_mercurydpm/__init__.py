"""granstat plugin: the ``mercurydpm`` source (MercuryDPM ``.fstat`` + ``.data`` and ``.restart`` files)."""

from granstat_mercurydpm.source import MercuryDPMSource

__all__ = ["MercuryDPMSource"]
