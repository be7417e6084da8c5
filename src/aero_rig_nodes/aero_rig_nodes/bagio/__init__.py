"""Bag I/O of the rig: rosbag2 bags (metadata.yaml + MCAP) via rosbags, read fast into numpy.

* ``BagWriter``  - context manager writing raw CDR messages; safe to SIGKILL (see writer.py).
* ``BagReader``  - context manager reading topics into structured arrays / DataFrames;
  ``recover=True`` reads an interrupted recording up to its last complete chunk.
* ``read_arrays`` / ``read_frames`` - the one-call forms.
* ``recover_bag`` - rewrite an interrupted recording into a valid bag.
* ``read_run_summary`` - the run's summary and verdict the recorder stored with the bag.
* ``rig_typestore`` - Jazzy types plus aero_rig_msgs, from the package's .msg files.
Errors are ``BagError`` subclasses (errors.py), each naming the file and the problem.
"""

from aero_rig_nodes.physics.lazy import lazy_exports

# Loaded on first use: the recorder needs the writer, not the readers (rosbags' high-level
# reader and mcap load in ~0.3 s, paid by every rig start otherwise).
__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "errors": ("BagCorruptError", "BagEmptyError", "BagError", "BagMetadataError", "BagNotFoundError",
               "BagRecoveryError", "BagTopicError", "BagTruncatedError", "BagTypeError", "BagWriteError"),
    "reader": ("BagReader", "TopicInfo", "read_arrays", "read_frames", "to_frame"),
    "recover": ("RecoveryReport", "recover_bag"),
    "summary": ("read_run_summary",),
    "typestore": ("rig_msgtypes", "rig_typestore"),
    "constants": ("COMPRESSIONS", "DEFAULT_CHUNK_SIZE"),
    "writer": ("BagWriter",),
})
