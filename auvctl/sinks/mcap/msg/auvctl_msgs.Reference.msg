# The reference eta_d = (x, y, z, psi) at one sample [m, m, m, rad], world frame.
std_msgs/Header header
float64 x
float64 y
float64 z
float64 psi
