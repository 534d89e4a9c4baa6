# The true state of the vehicle at one sample (Vu et al. 2024, Eqs. 1-2).
# eta = (x, y, z, psi) in the world frame: x, y, z right-handed with z up (z = -10 is 10 m deep),
# psi about +z; nu = (u, v, w, r) in the body frame. header.stamp: sim time; frame_id: world.
std_msgs/Header header
uint64 step
float64 t
float64 x
float64 y
float64 z
float64 psi
float64 u
float64 v
float64 w
float64 r
