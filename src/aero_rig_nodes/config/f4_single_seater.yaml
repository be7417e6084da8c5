# A Formula-4-class single-seater (FIA F4, Tatuus F4-T421 geometry) on the 7-post rig.
# SI units, unit in every key name. Load with aero_rig_nodes.physics.vehicle.CarParams.named("f4_single_seater").
#
# Sources (every number below says which, or "assumed"):
#  [T421-spec] Tatuus F4-T421, technical specifications: wheelbase 2750 mm, track 1510 mm front /
#              1460 mm rear, weight 570 kg including driver (Wikipedia "Tatuus F4-T421",
#              https://wikimili.com/en/Tatuus_F4-T421; 570 kg incl. driver is also the FIA F4 minimum).
#  [T421-man]  Tatuus T-421 user manual, release 2.1.0: sec. 4.2.1 (p. 87) aero-map datum, front
#              balance 40 % at the datum; sec. 5.1 (p. 93) ride height measured on the centre line at
#              each axle's vertical plane (https://www.easymanua.ls/tatuus/t-421/manual?p=87, p=94).
#  [FR20]      Formula Renault 2.0 (2009) chassis manual, "Suspension adjustment tables": initial body
#              heights front 25 mm / rear 35 mm, rear motion ratio 1.218 at zero wheel travel
#              (https://fr.scribd.com/document/426279359/FR20-3-Chassis-Partie2-En); a car of the same class.
# The published data of this class stop at geometry, mass and balance: inertias, rates, dampers,
# tyre stiffness, wings and the ride-height sensitivity of the aero map are ASSUMED (typical values
# for the class, each with its reasoning). Treat this set as a realistic example, not as the T421.
/**:
  ros__parameters:
    car:
      gravity_mps2: 9.80665
      chassis:
        sprung_mass_kg: 510.0          # 570 kg incl. driver [T421-spec] - 4 unsprung corners (60 kg, assumed)
        pitch_inertia_kgm2: 550.0      # assumed: dynamic index Iyy / (m a b) = 0.59 (mass near the CG)
        roll_inertia_kgm2: 60.0        # assumed: roll radius of gyration 0.34 m
        cg_to_front_axle_m: 1.641      # assumed 41 % of the total weight on the front axle, wheelbase 2.750 m [T421-spec]
        cg_to_rear_axle_m: 1.109       # wheelbase 2.750 m [T421-spec] - a
        cg_height_m: 0.30              # assumed (sprung CG above ground at trim)
      front_axle:
        track_m: 1.510                 # [T421-spec]
        unsprung_mass_kg: 14.0         # assumed (wheel, tyre, upright, brake, half the links)
        spring_rate_Npm: 65000.0       # assumed: 3.2 Hz front ride frequency with the 200 kN/m tyre
        motion_ratio: 0.90             # assumed (spring and damper travel per wheel travel, push-rod rocker)
        anti_roll_bar_Nmprad: 40000.0  # assumed (springs alone give 60 kN m/rad in roll at the front)
        tire_stiffness_Npm: 200000.0   # assumed (slick of this class, ~200 N/mm)
        tire_damping_Nspm: 150.0       # assumed (small radial damping of a racing tyre)
        bump_stop_gap_m: 0.020         # assumed (wheel travel from trim to the packer)
        bump_stop_rate_Npm: 500000.0   # assumed (at the wheel)
        damper:                        # assumed: low-speed bump/rebound 0.30/0.45 of the body's critical at the wheel
          bump_low_speed_Nspm: 1722.0
          bump_high_speed_Nspm: 689.0  # assumed digressive: 40 % of low speed above the knee
          bump_knee_mps: 0.05          # assumed (damper velocity)
          rebound_low_speed_Nspm: 2583.0
          rebound_high_speed_Nspm: 1033.0
          rebound_knee_mps: 0.05
      rear_axle:
        track_m: 1.460                 # [T421-spec]
        unsprung_mass_kg: 16.0         # assumed (driven wheels, larger tyres)
        spring_rate_Npm: 135000.0      # assumed: 3.6 Hz rear ride frequency with the 220 kN/m tyre
        motion_ratio: 0.95             # assumed; [FR20] gives 1/1.218 = 0.82 for a car of the class
        anti_roll_bar_Nmprad: 20000.0  # assumed
        tire_stiffness_Npm: 220000.0   # assumed
        tire_damping_Nspm: 150.0       # assumed
        bump_stop_gap_m: 0.025         # assumed
        bump_stop_rate_Npm: 500000.0   # assumed
        damper:                        # assumed, as the front (0.30/0.45 of the body's critical at the wheel)
          bump_low_speed_Nspm: 2862.0
          bump_high_speed_Nspm: 1145.0
          bump_knee_mps: 0.05
          rebound_low_speed_Nspm: 4294.0
          rebound_high_speed_Nspm: 1718.0
          rebound_knee_mps: 0.05
      aero:
        air_speed_mps: 50.0            # assumed trim speed (180 km/h)
        air_density_kgpm3: 1.225       # ISA sea level
        # Assumed on-track platform at the trim speed: 20 / 40 mm (rake 20 mm). With the springs
        # above, the map's downforce at 50 m/s compresses the car 11.8 / 9.4 mm from rest, so at
        # rest this car stands at 31.8 / 49.4 mm (platform_at_speed(config, 0)): above [FR20]'s
        # 25 / 35 mm initial body heights, which this file does not claim to reproduce.
        trim_front_ride_height_m: 0.020
        trim_rear_ride_height_m: 0.040
        theodorsen_model: jones_low_k
        map:
          # Assumed table from a stated form, at 50 m/s and 1.225 kg/m^3 (ride heights in m, forces in N):
          #   front = 980 - 8000 df + 3000 dr - 0.5 * 1.5e5 df^2,  rear = 1470 - 2000 df - 6000 dr - 0.5 * 1e5 dr^2
          #   df = rh_f - 0.020, dr = rh_r - 0.040. Total 2450 N = SCz 1.6 m^2 (assumed) at the datum,
          #   front balance 40 % there [T421-man]; ground effect: front load grows as the nose drops, rear
          #   load as the floor drops (assumed sensitivities). The cubic spline reproduces this form exactly.
          #   The wings' incidence change with pitch is NOT in the table (it is their Theodorsen term).
          reference_speed_mps: 50.0
          reference_density_kgpm3: 1.225
          front_ride_height_m: [0.005, 0.010, 0.020, 0.030, 0.040, 0.050]
          rear_ride_height_m: [0.020, 0.030, 0.040, 0.050, 0.065, 0.080]
          front_downforce_N: [1023.125, 1053.125, 1083.125, 1113.125, 1158.125, 1203.125,
                              992.5, 1022.5, 1052.5, 1082.5, 1127.5, 1172.5,
                              920.0, 950.0, 980.0, 1010.0, 1055.0, 1100.0,
                              832.5, 862.5, 892.5, 922.5, 967.5, 1012.5,
                              730.0, 760.0, 790.0, 820.0, 865.0, 910.0,
                              612.5, 642.5, 672.5, 702.5, 747.5, 792.5]
          rear_downforce_N: [1600.0, 1555.0, 1500.0, 1435.0, 1318.75, 1180.0,
                             1590.0, 1545.0, 1490.0, 1425.0, 1308.75, 1170.0,
                             1570.0, 1525.0, 1470.0, 1405.0, 1288.75, 1150.0,
                             1550.0, 1505.0, 1450.0, 1385.0, 1268.75, 1130.0,
                             1530.0, 1485.0, 1430.0, 1365.0, 1248.75, 1110.0,
                             1510.0, 1465.0, 1410.0, 1345.0, 1228.75, 1090.0]
          interpolation: cubic
        front_wing:
          x_m: 2.291                   # assumed: 0.65 m ahead of the front axle
          chord_m: 0.30                # assumed (main plane + flap)
          span_m: 1.30                 # assumed
          elastic_axis_a: -0.5         # assumed: pylons at the quarter chord (no circulatory moment)
          lift_slope_per_rad: 4.3      # assumed: 2 pi AR / (AR + 2), AR = 4.3
          lift_coefficient: 1.2        # assumed: 717 N of the front axle's 980 N at the datum
          incidence_from_pitch: true
          halves: true
        rear_wing:
          x_m: -1.659                  # assumed: 0.55 m behind the rear axle
          chord_m: 0.35                # assumed
          span_m: 0.90                 # assumed
          elastic_axis_a: -0.5         # assumed
          lift_slope_per_rad: 4.0      # assumed: low aspect ratio with end plates
          lift_coefficient: 1.5        # assumed: 723 N of the rear axle's 1470 N at the datum
          incidence_from_pitch: true
          halves: false
      loaders:
        front_x_m: 1.641               # assumed: over the front axle line
        front_y_m: 0.30                # assumed: loader pads on the chassis sides
        rear_x_m: -0.909               # assumed: 0.2 m ahead of the rear axle (gearbox pad)
        force_limit_N: 10000.0         # assumed actuator rating
        bandwidth_hz: 40.0             # assumed force-loop bandwidth (first order)
      nonlinear:
        damper_curves: true
        bump_stops: true
        tire_lift_off: true
