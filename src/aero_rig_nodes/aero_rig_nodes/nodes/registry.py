"""Every parameter a rig node declares, by name: what a params file may hold.

A shared ``/**`` section carries keys for several nodes; a key no rig node declares
is a mistake (a typo, a stale file) and is refused by ``param_check``.
"""
from __future__ import annotations

import dataclasses
from functools import lru_cache

__all__ = ["rig_parameter_names", "physics_sections"]


@lru_cache(maxsize=1)
def physics_sections() -> dict[str, tuple[str, ...]]:
    """The physics core's sections as the nodes declare them: section -> keys."""
    from aero_rig_nodes.physics.effects import parameter_declarations
    from aero_rig_nodes.physics.params import RigParams

    from aero_rig_nodes.nodes.vehicle_params import car_param_specs

    out = {name: tuple(f.name for f in dataclasses.fields(cls)) for name, cls in RigParams._SECTIONS.items()}
    out["effects"] = tuple(d.name.split(".", 1)[1] for d in parameter_declarations())
    out["car"] = tuple(spec.name.split(".", 1)[1] for spec in car_param_specs())
    return out


@lru_cache(maxsize=1)
def rig_parameter_names() -> frozenset[str]:
    """Names declared by any rig node (node settings, supervision, the physics sections)."""
    from aero_rig_nodes.nodes.declarations import NODE_PARAMS
    from aero_rig_nodes.nodes.supervision import SUPERVISION_PARAMS
    from aero_rig_nodes.nodes.vehicle_params import car_param_specs

    names = {spec.name for specs in NODE_PARAMS.values() for spec in specs}
    names |= {spec.name for spec in SUPERVISION_PARAMS}
    names |= {spec.name for spec in car_param_specs()}
    names |= {f"{section}.{key}" for section, keys in physics_sections().items() for key in keys}
    names.add("gravity_mps2")
    return frozenset(names)
