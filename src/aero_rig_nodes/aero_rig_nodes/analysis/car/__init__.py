"""The 7-post rig's analysis: what a race engineer reads off a full-car run (ROS-free).

* ``record``     - ``CarRecord``: chassis, corners, loaders and posts of one run on one tick grid;
* ``from_bag``   - bag arrays (read by ``aero_rig_nodes.bagio``) -> a ``CarRecord``, streamed;
* ``model``      - the physics core's car and the rig's sampled loop, as the record samples them;
* ``spectra``    - H1 with coherence from band-averaged whole-record spectra (one or several inputs);
* ``modal_fit``  - natural frequencies and damping ratios by a common-pole rational fit;
* ``excitations``/``frf`` - the test windows per mode, their FRFs against both models;
* ``metrics``    - grip per corner, platform, aero load and balance, dampers, body motion;
* ``plots`` / ``markdown`` / ``report`` - the report folder (``write_car_report``).

The maths of every modelled quantity is the physics core's (``physics.vehicle``); this
package measures and compares. No rclpy or rosbags import here (docs/architecture.md).
"""

from .excitations import ModeTest, find_tests
from .frf import FRF_OUTPUTS, ModeFrf, ModeMatch, mode_frfs
from .from_bag import (BYTES_PER_TICK, CAR_NEEDED_TOPICS, CAR_USED_TOPICS, CarRecordBuilder,
                       car_record_from_bag_arrays, corners_in_bag)
from .metrics import (AeroMetrics, BodyMetrics, CornerGrip, DamperMetrics, RideHeightMetrics, aero_metrics,
                      body_metrics, damper_metrics, damper_velocity_mps, grip_metrics, ride_height_metrics)
from .modal_fit import IdentifiedMode, RationalFit, identify_modes, vector_fit
from .model import CarModel
from .record import CarRecord
from .report import CarReportOptions, CarRunAnalysis, analyse_car_run, write_car_report
from .spectra import BandSpectra, band_h1, band_spectra

__all__ = [
    "ModeTest", "find_tests", "FRF_OUTPUTS", "ModeFrf", "ModeMatch", "mode_frfs",
    "BYTES_PER_TICK", "CAR_NEEDED_TOPICS", "CAR_USED_TOPICS", "CarRecordBuilder", "car_record_from_bag_arrays",
    "corners_in_bag", "AeroMetrics", "BodyMetrics", "CornerGrip", "DamperMetrics", "RideHeightMetrics",
    "aero_metrics", "body_metrics", "damper_metrics", "damper_velocity_mps", "grip_metrics", "ride_height_metrics",
    "IdentifiedMode", "RationalFit", "identify_modes", "vector_fit", "CarModel", "CarRecord",
    "CarReportOptions", "CarRunAnalysis", "analyse_car_run", "write_car_report", "BandSpectra", "band_h1",
    "band_spectra",
]
