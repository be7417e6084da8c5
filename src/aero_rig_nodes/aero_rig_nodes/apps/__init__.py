"""Applications that wire several rig nodes together in one process: the in-process rig
graph (``graph``: what the tests and the track replay spin), a drive iteration's rig run
(``replay_rig``) and a setup study's check on the node graph (``study_graph``). The nodes
themselves live in ``nodes``; the commands that use these in ``cli``."""
