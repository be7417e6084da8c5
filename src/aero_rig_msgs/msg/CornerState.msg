# Quarter-car corner state computed by the plant at one tick, REP 103 SI units.
# Displacements are from the rig's zero (static car, no aero load), positive up.

uint8 CORNER_FRONT_LEFT=0
uint8 CORNER_FRONT_RIGHT=1
uint8 CORNER_REAR_LEFT=2
uint8 CORNER_REAR_RIGHT=3

std_msgs/Header header
uint64 seq                       # tick index; equals the seq of the PostState it used
uint8 corner
float64 road_disp_m              # post displacement this tick was computed with
float64 sprung_disp_m
float64 sprung_vel_mps
float64 sprung_acc_mps2
float64 unsprung_disp_m
float64 unsprung_vel_mps
float64 unsprung_acc_mps2
float64 suspension_deflection_m  # sprung - unsprung (extension positive)
float64 tire_deflection_m        # road - unsprung (compression positive)
float64 tire_load_n              # tyre (contact-patch) load change from the static load, compression positive
float64 aero_force_applied_n     # aero force on the sprung mass used this tick, positive down
