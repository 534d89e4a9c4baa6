# The actuator chain at one sample: the controller's command (zero on unactuated DOFs), the
# actuator output (the command when no actuator limits are set), the disturbance on the inputs,
# and the applied force = actuator output + disturbance.
std_msgs/Header header
auvctl_msgs/Dof4 commanded
auvctl_msgs/Dof4 actuator
auvctl_msgs/Dof4 disturbance
auvctl_msgs/Dof4 applied
