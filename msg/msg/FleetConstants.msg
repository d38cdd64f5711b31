# The model constants of the fleet that fleet_sim emulates, published once
# per run, reliable and transient local (a controller that starts later still
# gets it). ground_control refuses a policy or settings that do not fit them.
std_msgs/Header header
float64 epoch_period     # T, s: one epoch (slot) of the model
float64 unit_m           # metres per model unit
float64 area_side        # L, units
float64 d_max            # longest move per epoch, units
float64 altitude         # serving altitude H, units
float64 h_min            # ground altitude, units
float64 e_cap            # battery capacity E_cap, unit·s
float64 e_thre           # quit threshold E_Thre, unit·s
