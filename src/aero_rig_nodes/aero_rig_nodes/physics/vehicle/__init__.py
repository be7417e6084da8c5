"""The vehicle core: the full car on a 7-post rig (4 wheel posts, 3 aero loaders), and the
quarter car as a configuration of the same code. ROS-free (numpy, scipy, python-control).

Conventions (every module here):

* Axes ISO 8855 / REP 103: x forward, y left, z up; positions from the sprung CG. SI units.
* Body coordinates: heave z (m, up), pitch theta (rad, positive nose DOWN: right-hand about
  +y), roll phi (rad, positive left side UP: right-hand about +x); a body point (x_i, y_i)
  moves z_i = z - x_i theta + y_i phi. The quarter car's body has heave only.
* Corner ids FL=0, FR=1, RL=2, RR=3; loader ids FL=0, FR=1, rear=2 (``aero_rig_msgs``).
* Aero and external forces on the body positive DOWN (downforce), as in ``physics``;
  compression and extra tyre load positive; states are deviations from the static
  equilibrium at trim (gravity + trim downforce on the rig).

Modules: ``params`` (CarParams, the YAML), ``config`` (VehicleConfig: the arrays every model
is built from), ``geometry`` (ids, kinematics, loader split), ``mechanics`` (M, C, K),
``wings`` (Theodorsen heave + pitch on the inverted wing), ``aeromap`` (steady map),
``aero_terms`` (the linear aero on the body), ``statespace`` (plant_ss, car_ss), ``modes``
(modes, FRFs), ``discrete`` (DiscreteCar, the plant node's model), ``loader`` (LoaderModel,
the aero_load node's model), ``loop`` (plant <-> loaders as the node graph runs it),
``simulate`` (offline linear and nonlinear), ``corner_forces`` (damper curves, bump stops,
lift-off), ``statics`` (static equilibrium, aero platform), ``checks`` (the physics report's numbers),
``schema`` (parameter validation).
"""

from aero_rig_nodes.physics.lazy import lazy_exports

from .modes import Mode, frf, modes  # eager: ``modes`` is also the module's name (see physics.lazy)

# Loaded on first use (``physics.lazy``): importing the package costs nothing.
__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "aeromap": ('AeroMap', 'AeroMapLinear'),
    "config": ('AERO_MODELS', 'VehicleConfig'),
    "discrete": ('CAR_STATE_FIELDS', 'CarState', 'DiscreteCar'),
    "geometry": (
        'BODY_DOF', 'CORNER_NAMES', 'FL', 'FR', 'LOADER_FRONT_LEFT', 'LOADER_FRONT_RIGHT', 'LOADER_NAMES',
        'LOADER_REAR', 'RL', 'RR', 'LoaderSplit'
    ),
    "loader": ('CarAeroLoads', 'LoaderLoad', 'LoaderModel'),
    "loop": ('car_loop_ss', 'loop_labels', 'run_car_loop', 'simulate_car_loop'),
    "params": ('CarParams',),
    "simulate": ('CarSimulator', 'NonlinearCar', 'simulate_nonlinear'),
    "statespace": ('CORNER_FIELDS', 'car_ss', 'plant_ss'),
    "statics": ('StaticState', 'platform_at_speed', 'static_state', 'static_tire_load_N'),
    "wings": ('WingStrip', 'strip_loads_frf'),
})
__all__ += ["Mode", "frf", "modes"]
