# One UAV's move for one epoch, from ground_control to the fleet.
std_msgs/Header header   # stamp: start of the epoch it is for; frame_id "map"
uint32 epoch             # the epoch t this command is for
float64 direction        # alpha, radians in [0, 2*pi), counter-clockwise from +x (east)
float64 distance         # metres in [0, d_max]; 0 = hover
