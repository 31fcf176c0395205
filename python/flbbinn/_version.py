"""The installed package's version (one place, imported by the modules that record it)."""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("flbbinn")
except PackageNotFoundError:  # pragma: no cover
    __version__ = "0.0.0"
