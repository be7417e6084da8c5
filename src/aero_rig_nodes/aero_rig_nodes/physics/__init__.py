"""ROS-free physics core of the aero rig.

Theodorsen heave aerodynamics with Jones' C(k) (``aero``), the 2-DOF quarter
car with and without the wing (``quarter_car``), time responses and metrics
(``response``), the discrete aero filter (``discretise``), the plant node's
discrete model and the offline simulator (``plant``), the plant/aero loop with
its sample delay (``loop``), and the paper's tables (``paper``).

Conventions: SI units; heave and displacements positive UP; aerodynamic and
external forces on the sprung mass positive DOWN (downforce); compression and
extra tire load positive. No rclpy or rosbags imports anywhere in here.

The names below are loaded on first use (PEP 562): a rig node that needs only the road
or the vehicle core does not pay for python-control, scipy.signal and matplotlib (about
2 s of CPU per process, and a 7-post rig starts ten) just by importing ``physics``.
"""

from aero_rig_nodes.physics.lazy import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "aero": (
        'JONES_HIGH_K', 'JONES_LOW_K', 'K_SWITCH', 'JonesCoefficients', 'TheodorsenModel',
        'TimeDomainModel', 'added_mass_downforce_N', 'added_mass_kg', 'circulatory_damping_Nspm',
        'circulatory_ss', 'heave_acceleration_frf', 'heave_position_frf', 'jones_polynomials',
        'lift_coefficient_from_downforce', 'paper_bode', 'reduced_frequency', 'reduced_time_s',
        'steady_downforce_N', 'theodorsen', 'theodorsen_exact', 'theodorsen_jones', 'theodorsen_tf'
    ),
    "discretise": ('DiscreteAeroFilter', 'Method', 'discretisation_error', 'require_rate', 'sample_circulatory'),
    "errors": ('ParameterError', 'PhysicsError', 'SampleRateError'),
    "loop": ('LOOP_FIELDS', 'equivalent_modes', 'node_loop_ss', 'run_node_loop', 'simulate_node_loop'),
    "modal": ('ModalSimulator', 'discretise_exact'),
    "params": ('QuarterCarParams', 'RigParams', 'WingParams', 'default_params_path'),
    "plant": ('CORNER_FIELDS', 'CornerState', 'DiscreteQuarterCar', 'OfflineSimulator'),
    "quarter_car": (
        'AERO_OUTPUT', 'INPUTS', 'OUTPUTS', 'mechanical_ss', 'quarter_car_ss', 'road_transfer_functions',
        'sprung_mass_kg'
    ),
    "response": (
        'Response', 'StepMetrics', 'lift_off', 'simulate', 'sine_response', 'static_tire_load_N',
        'step_metrics', 'step_response', 'tire_compression_m', 'tire_load_change_N', 'tire_load_N'
    ),
})
