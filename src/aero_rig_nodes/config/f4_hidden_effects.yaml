# The F4 single-seater as it is on the rig, beyond its car file (f4_single_seater.yaml): what
# `rig_loop --truth` puts in the plant (car_plant car_effects_file:=) and the loop must find.
# Effects at named corners (FL FR RL RR) and terms of the car (at an axle or the body), SI
# units; the format: physics/effects/placed.py.
#  - a packer at the rear left the car file does not list: engages 2 mm beyond the 6.0 mm
#    wheel travel at trim (the loaders' trim downforce at 50 m/s);
#  - the front-right spring 8 kN/m stiffer at the wheel than its axle's (a mis-fitted spring).
car_effects:
  - {name: bump_stop, at: RL, gap_m: 0.008, stiffness_Npm: 60000.0}
  - {name: spring_error, at: FR, delta_Npm: 8000.0}
