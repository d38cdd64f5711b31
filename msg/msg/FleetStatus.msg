# The fleet and its users at one epoch, published by fleet_sim once per epoch.
uint8 WAITING=0
uint8 ASCENDING=1
uint8 SERVING=2
uint8 QUIT=3

std_msgs/Header header
uint32 epoch
uint32 served_users
uint32 total_users
float64 score            # (served/total)^beta, the epoch's reward
string[] uav_names       # "uav1", ...
uint8[] uav_status       # per UAV, the constants above
