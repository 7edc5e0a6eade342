"""The installed version of granstat."""

from importlib import metadata as _metadata

try:
    __version__ = _metadata.version("granstat")
except _metadata.PackageNotFoundError:  # running from a source tree without installing
    __version__ = "0.0.0+unknown"
