"""YAML text to Python values, through libyaml where PyYAML was built with it.

PyYAML's pure-Python loader takes ~12 ms for a car params file (8 kB) and every rig process
reads one or two (a 7-post bring-up reads them ~20 times across its processes); libyaml's
parser gives the same values in ~1.3 ms: the same safe constructor and resolver run on its
events (plain data, no Python objects, the same implicit types, YAML 1.1's included: ``1.0e+30``
is a float and ``1.0e30`` a string under both).
"""
from __future__ import annotations

from typing import Any

import yaml

__all__ = ["load_yaml"]

_LOADER = getattr(yaml, "CSafeLoader", yaml.SafeLoader)


def load_yaml(text: str) -> Any:
    """``yaml.safe_load`` of ``text``, faster (raises ``yaml.YAMLError`` as it does)."""
    return yaml.load(text, Loader=_LOADER)  # noqa: S506 (a safe loader)
