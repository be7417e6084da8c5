"""A thin stand-in for the ``ros2`` command line, because ros2cli is not installable from
PyPI: ``ros2 run``, ``pkg``, ``topic``, ``node``, ``param``, ``interface`` and ``bag``
(``shim`` dispatches; ``graph`` and ``graph_verbs`` query the running graph; ``bag`` is
info, play and record on the rig's bag I/O). ``ros2_ws/tools/bin/ros2`` runs it, last on
PATH: a real ros2cli, where installed, wins."""
