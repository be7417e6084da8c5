"""Fixtures for node tests: the rig graph in one process, on a private context."""
from __future__ import annotations

import pytest


@pytest.fixture
def rig_graph(ros_context):
    """Factory: rig_graph(**RigGraph kwargs); every graph made is closed at teardown."""
    from aero_rig_nodes.nodes.graph import RigGraph

    made = []

    def make(**kwargs):
        graph = RigGraph(ros_context, **kwargs)
        made.append(graph)
        return graph

    yield make
    for graph in made:
        graph.close()
