"""Modules loaded when first used, so that ``flbbinn --help`` and ``import flbbinn``
do not pay for numpy, pydantic and the compute modules they may never touch.

A module that loads another lazily names it twice, at its top: under
``if TYPE_CHECKING:`` as a plain import (for the type checker, and for the house
rules of tests/test_layers.py, which see the import edge), and in the ``else:`` branch
as ``name = lazy_import("flbbinn.module")``; tests/test_layers.py checks that the two
lists agree.
"""

from __future__ import annotations

import importlib.util
import sys
from types import ModuleType


def lazy_import(name: str) -> ModuleType:
    """The module `name`, executed on its first attribute access
    (`importlib.util.LazyLoader`); the module itself when already imported."""
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.find_spec(name)
    if spec is None or spec.loader is None:
        raise ModuleNotFoundError(f"no module named {name!r}", name=name)
    loader = importlib.util.LazyLoader(spec.loader)
    spec.loader = loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    loader.exec_module(module)
    parent, _, child = name.rpartition(".")
    if parent:  # as an import would: the package's attribute
        setattr(sys.modules[parent], child, module)
    return module
