# The ocean current's velocity at one sample [m/s], world frame (x, y; z up).
std_msgs/Header header
float64 x
float64 y
