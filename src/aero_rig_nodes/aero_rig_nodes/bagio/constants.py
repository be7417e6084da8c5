"""The recorder's format choices, apart from the writer so that a node's parameter table
can name them without loading rosbags (``nodes.declarations``)."""

COMPRESSIONS = ("none", "zstd")
DEFAULT_CHUNK_SIZE = 256 * 1024  # bytes of records per MCAP chunk (what a SIGKILL can lose)
PARAMS_KEY = "aero_rig.params"   # metadata custom_data: the run's params file (ROS 2 params YAML text)
