"""Analysis of rig runs: measured records, metrics, transfer functions, plots, reports.

* ``measured``  - the measured-data CSV contract: ``MeasuredRecord``, ``load_csv``, ``write_csv``;
* ``from_bag``  - bag arrays (read by ``aero_rig_nodes.bagio``) -> a ``MeasuredRecord`` on header stamps;
* ``metrics``   - step (physics core), ride/platform, grip (tyre load), aero load metrics;
* ``bode``      - sine-dwell fits (paper Eqs. 6-9) and H1 with coherence, as ``BodeData``;
* ``segments``  - a run split into steps and excitations;
* ``plots`` / ``report`` - figures and the report folder (``write_report``);
* ``car``       - the 7-post rig's full car: ``CarRecord`` from bag arrays, grip per corner,
  platform, aero balance, FRFs per test mode with identified modes, dampers
  (``write_car_report``).

No rclpy or rosbags import anywhere in here (docs/architecture.md): callers read bags with bagio
and pass the arrays in. The physics maths is the physics core's; this package only
measures and compares.
"""

from .bode import (BodeComparison, BodeData, Dwell, SineFit, db, deg, fit_sine, h1_bode, model_frf,
                   sine_dwell_bode, wrap_deg)
from .errors import AnalysisError, BagDataError, InsufficientDataError
from .from_bag import NEEDED_TOPICS, USED_TOPICS, BagRecordBuilder, record_from_bag_arrays
from .measured import MeasuredDataError, MeasuredRecord, load_csv, validate, write_csv
from .metrics import (AeroMetrics, GripMetrics, RideMetrics, aero_metrics, grip_metrics, ride_metrics,
                      step_metrics_of, total_tire_load_N)
from .markdown import headline
from .report import RunAnalysis, analyse_run, write_report
from .segments import Segment, find_segments
from .car import CarRecord, CarRecordBuilder, CarReportOptions, car_record_from_bag_arrays, write_car_report

__all__ = [
    "BodeComparison", "BodeData", "Dwell", "SineFit", "db", "deg", "fit_sine", "h1_bode", "model_frf",
    "sine_dwell_bode", "wrap_deg",
    "AnalysisError", "BagDataError", "InsufficientDataError",
    "NEEDED_TOPICS", "USED_TOPICS", "BagRecordBuilder", "record_from_bag_arrays",
    "MeasuredDataError", "MeasuredRecord", "load_csv", "validate", "write_csv",
    "AeroMetrics", "GripMetrics", "RideMetrics", "aero_metrics", "grip_metrics", "ride_metrics",
    "step_metrics_of", "total_tire_load_N",
    "RunAnalysis", "analyse_run", "headline", "write_report",
    "Segment", "find_segments",
    "CarRecord", "CarRecordBuilder", "CarReportOptions", "car_record_from_bag_arrays", "write_car_report",
]
