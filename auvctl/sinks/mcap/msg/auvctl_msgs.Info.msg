# The controller's diagnostics at one sample: values[i] is labels[i], named "<name>.<label>"
# (e.g. "S.surge" for the HSMC's sliding variable). The labels are the same in every message.
std_msgs/Header header
string[] labels
float64[] values
