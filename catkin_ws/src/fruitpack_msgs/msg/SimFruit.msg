# Ground truth of one simulated fruit (published under /sim/ for evaluation and training only).
int32 id
string kind
geometry_msgs/Pose pose          # in world
string location                  # crate | tray | gripper | table | floor | other
int32 cell_row                   # tray cell when location == tray, else -1
int32 cell_col
float64 max_contact_force        # largest contact normal force since the scene was built [N]
