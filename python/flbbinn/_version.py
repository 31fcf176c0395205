"""The package's version (one place, imported by the modules that record it): the
native module's, which maturin builds from the workspace's version, so the Python
package and its core never disagree (and no package metadata is read at import)."""

from ._core import __version__

__all__ = ["__version__"]
