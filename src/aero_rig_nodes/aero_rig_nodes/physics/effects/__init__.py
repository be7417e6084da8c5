"""Effects the nominal car lacks (written for one corner, placed at any corner of the car), and the simulators that run them.

``REGISTRY`` maps each effect's name to its instance. To add an effect: write a small
``Effect`` subclass (name, parameters with SI units, bounds and a neutral default, the
force it adds; ``linear_terms`` if it is linear) in a module here, decorate it with
``@register`` and import the module below. ROS-free, like the rest of ``physics``.
"""

from aero_rig_nodes.physics.lazy import lazy_exports

from . import aero_effects, parameter_errors, stiction, suspension, tyre  # noqa: F401  (registers the effects)

# The simulator (python-control, scipy.signal) loads on first use: the rig nodes list the
# effects' parameters at start-up and need nothing else from here.
__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "base": ("FORCE_FIELDS", "REGISTRY", "SIGNAL_INPUTS", "Effect", "Forces", "LinearTerms", "Parameter", "Signals",
             "get_effect", "register"),
    "effect_set": ("EffectSet", "ParamDeclaration", "load_model", "parameter_declarations", "write_params_yaml"),
    "parameter_errors": ("ParameterErrorEffect",),
    "holds": ("INPUT_HOLDS", "road_slope", "road_velocity", "sample_road_velocity"),
    "lti": ("MODEL_OUTPUTS", "SIM_INPUTS", "SimResult", "effect_ss", "static_outputs"),
    "simulate": ("EffectSimulator", "run_batch", "scheme_error", "substeps_for_mass"),
    "truth_car": ("TruthQuarterCar",),
    "on_car": ("CarEffect", "CarEffectSimulator", "CarSimResult", "car_with_effects"),
    "placed": ("PlacedEffects",),
    "truth_full_car": ("TruthFullCar",),
    "car_terms": ("CAR_TERMS", "CarTerm", "apply_car_term", "car_term_places"),
    "across_axle": ("AXLE_EFFECTS", "AntiRollBarLash", "car_effect"),
})
