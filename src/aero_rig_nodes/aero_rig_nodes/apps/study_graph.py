"""A study case re-run on the rig's node graph: the check that the offline study is the rig.

A study's cases run on the core's offline car (``analysis.study.cases``: aero closed inside,
no loop delay). ``graph_case`` runs the same setup and test on the lockstep node graph in
this process (``graph.RigGraph``: the posts, the plant and the aero loaders as `ros2 run`
starts them, ideal posts, a fresh rclpy context) and measures the same objectives from what
the plant publishes: CornerState's tyre load per corner and ChassisState's ride heights and
heave acceleration over the test's full-level window. What may differ, and by how little,
is the graph's one-sample aero loop delay (the loaders answer tick k from the body's state
at tick k) and the posts' held velocity; ``compare`` states the relative differences.
"""
from __future__ import annotations

from typing import Any, Mapping

import numpy as np

from aero_rig_nodes.analysis.study.cases import full_level_window, objectives_of
from aero_rig_nodes.analysis.study.spec import StudySpec
from aero_rig_nodes.nodes.road_post import IDEAL_POST
from aero_rig_nodes.physics import RigParams

__all__ = ["graph_parameters", "graph_case", "compare", "GRAPH_OBJECTIVES"]

# What the graph's messages measure (aero balance needs the loaders' split, not compared here).
GRAPH_OBJECTIVES = ("cpl_variation_N", "cpl_variation_front_N", "cpl_variation_rear_N", "ride_height_variation_m",
                    "ride_height_variation_front_m", "ride_height_variation_rear_m", "body_acc_rms_mps2")


def graph_parameters(spec: StudySpec, values: Mapping[str, float], aero: str) -> tuple[dict, dict]:
    """(shared, post) node parameter overrides for the case: the car, the aero model, the test."""
    car, test = spec.with_values(values)
    if isinstance(car, RigParams):
        shared: dict[str, Any] = {f"{section}.{k}": float(v) for section in ("quarter_car", "wing")
                                  for k, v in getattr(car, section).to_dict().items()}
    else:
        shared = {name: (list(value) if isinstance(value, (list, tuple)) else value)
                  for name, value, _meta in car.flat_items()}
    shared.update({"rig": spec.rig, "aero_model": aero, "rate_hz": spec.rate_hz})
    post = {**IDEAL_POST, **{f"test.{k}": (list(v) if isinstance(v, tuple) else v)
                             for k, v in test.to_dict().items()}}
    return shared, post


def graph_case(spec: StudySpec, values: Mapping[str, float], aero: str, *, timeout_s: float = 600.0
               ) -> dict[str, float]:
    """The case's objectives measured on the node graph (``GRAPH_OBJECTIVES`` the rig has)."""
    import rclpy
    from rclpy.signals import SignalHandlerOptions

    from aero_rig_nodes.apps.graph import RigGraph

    shared, post = graph_parameters(spec, values, aero)
    n = int(round(spec.test.duration_s * spec.rate_hz))
    context = rclpy.Context()
    rclpy.init(context=context, signal_handler_options=SignalHandlerOptions.NO)
    try:
        graph = RigGraph(context, rig=spec.rig, aero=aero != "none", shared=shared, post=post)
        try:
            if not graph.run_ticks(n, timeout_s):
                raise TimeoutError(f"the node graph reached tick {graph.plant.k} of {n} in {timeout_s:g} s")
            n_corners = len(graph.posts)
            graph.spin_until(lambda: len(graph.corners) >= n_corners * n and len(graph.chassis) >= n, 30.0)
            out = _outputs(graph, spec, n)
            config = graph.plant.vehicle.config
        finally:
            graph.close()
    finally:
        rclpy.try_shutdown(context=context)
    measured = objectives_of(out, config)
    return {k: v for k, v in measured.items() if k in GRAPH_OBJECTIVES}


def _outputs(graph, spec: StudySpec, n: int) -> dict[str, np.ndarray]:
    """The plant's messages as the core's output labels, over the full-level window."""
    config = graph.plant.vehicle.config
    corners = sorted((c for c in graph.corners if c.seq < n), key=lambda c: (c.seq, c.corner))
    chassis = sorted((c for c in graph.chassis if c.seq < n), key=lambda c: c.seq)
    load = np.array([c.tire_load_n for c in corners]).reshape(-1, config.n_corners)
    window = full_level_window(spec.test, n, spec.dt_s)
    out = {f"tire_load_change_N[{name}]": load[window, i] for i, name in enumerate(config.corner_names)}
    front = np.array([c.front_ride_height_m for c in chassis])[window]
    rear = np.array([c.rear_ride_height_m for c in chassis])[window]
    heights = {"front": front, "rear": rear, "axle": front}
    out.update({f"ride_height_change_m[{a}]": heights[a] for a in config.axle_names})
    out["heave_acc_mps2"] = np.array([c.heave_acc_mps2 for c in chassis])[window]
    return out


def compare(study_row: Mapping[str, float], graph: Mapping[str, float]) -> dict[str, dict[str, float]]:
    """Per objective: the study's value, the graph's, their relative difference."""
    return {k: {"study": float(study_row[k]), "graph": float(v),
                "relative_difference": float(abs(v - study_row[k]) / abs(study_row[k])) if study_row[k] else
                float("nan")} for k, v in graph.items() if k in study_row}
