# A force or moment per DOF of the 4-DOF model: surge, sway, heave [N] and yaw [N m], body frame.
float64 surge
float64 sway
float64 heave
float64 yaw
