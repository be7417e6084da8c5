"""Package exports loaded on first use (PEP 562), for the packages of the physics core.

Why: a rig node imports only what it runs, but ``from physics.vehicle import X`` runs the
package's ``__init__`` first; eager re-exports there would load python-control,
scipy.signal and matplotlib (about 2 s of CPU per process; a 7-post rig starts ten).
"""
from __future__ import annotations

import importlib
import pkgutil
from typing import Any, Callable, Mapping


def lazy_exports(package: str, exports: Mapping[str, tuple[str, ...]]
                 ) -> tuple[list[str], Callable[[str], Any], Callable[[], list[str]]]:
    """(``__all__``, ``__getattr__``, ``__dir__``) for ``package`` from {module: names}.

    A name may not be a submodule's name too: importing the submodule would bind the
    package attribute to the module, and the lazy name would never be looked up
    (import such a name eagerly in the package instead).
    """
    where = {name: module for module, names in exports.items() for name in names}
    pkg = importlib.import_module(package)
    clash = sorted(set(where) & {m.name for m in pkgutil.iter_modules(pkg.__path__)})
    if clash:
        raise ImportError(f"{package}: lazy names {clash} are also submodules; import them eagerly")
    namespace = pkg.__dict__

    def getattr_(name: str) -> Any:
        module = where.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        value = getattr(importlib.import_module(f".{module}", package), name)
        namespace[name] = value
        return value

    def dir_() -> list[str]:
        return sorted(set(namespace) | set(where))

    return sorted(where), getattr_, dir_
