# The paper's quarter car and wing (Briet Blanes, Suarez Marcelo, Scalabroni;
# sections 2 and 5.2). SI units, unit in every key name.
#
# One file for both worlds: a ROS 2 params file (`--params-file`, the `/**` section
# applies to every rig node) and the physics core's parameter file
# (aero_rig_nodes.physics.RigParams.from_yaml unwraps `ros__parameters`).
# Unknown/missing keys and bad values are errors (nothing is clamped).
/**:
  ros__parameters:
    quarter_car:
      sprung_mass_kg: 40.0            # includes the wing's structure
      unsprung_mass_kg: 8.0
      tire_stiffness_Npm: 15000.0     # ku ("wheel stiffness" in the paper)
      suspension_stiffness_Npm: 2000.0
      suspension_damping_Nspm: 1200.0
    wing:
      chord_m: 0.241                  # NACA 63415
      span_m: 1.0                     # the paper's forces are per metre of span
      air_speed_mps: 50.0
      air_density_kgpm3: 1.204        # air at 20 degC, 1 atm (the paper states 20 degC, no value)
      # Steady CL in the downforce sense at 3.15 deg: from the CFD downforce
      # 245.23 N (Table 1) with q = 1/2 rho U^2 = 1505 Pa -> 0.6762. The paper prints
      # 0.66 (Table 7); the wind-tunnel value interpolated from Table 6 is 0.7136.
      lift_coefficient: 0.6762
    gravity_mps2: 9.80665
