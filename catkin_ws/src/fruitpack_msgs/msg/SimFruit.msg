# Ground truth of one simulated fruit (published under /sim/ for evaluation and training only).
int32 id
string kind
geometry_msgs/Pose pose          # in world
string location                  # crate | tray | reject | gripper | table | floor | other
int32 cell_row                   # tray cell when location == tray, else -1
int32 cell_col
# Damage since the scene was built (fruitpack.sim.damage):
float64 max_grip_force           # largest normal force of one finger on the fruit [N]
bool left_crate                  # impacts count from the moment the fruit left the crate
float64[] impact_speed           # each impact episode's normal approach speed [m/s]
float64[] impact_peak_force      # its peak normal force, filtered over 3 ms [N]
float64[] impact_energy          # 1/2 m v^2 at that speed [J]
float64 bruise_energy            # the kind's bruise threshold for this fruit's mass [J]
uint32 bruise_events             # impacts whose energy reached it
# A graded kind's truth (fruitpack.sim.defects.graded_truth; "" and false for other kinds):
string grade                     # under fruitpack_description/config/grading.yaml
bool defective                   # it carries a skin defect
bool best_side_up                # it lies with its best side up now
