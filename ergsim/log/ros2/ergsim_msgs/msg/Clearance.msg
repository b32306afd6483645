# Distances from the robot to each obstacle and margins to each limit (ergsim's
# /constraints/clearance channel), as `ergsim export --ros2` writes it on /ergsim/clearance.
# A value that ergsim left out (not computed this tick, not finite) is NaN here.

std_msgs/Header header              # stamp: the simulation time; frame_id: empty
string[] obstacle_names             # the obstacles (people's parts included), as the scenario names them
float64[] clearance                 # least signed distance of the ERG's body model to each, m (negative inside)
float64[] mesh_clearance            # the collision meshes' least signed distance to each (PyBullet), m
float64[] perceived_clearance       # the body model's clearance to where perception places it, m (NaN: static)
float64[] delta                     # each obstacle's static safety margin delta, m
string[] limit_names                # joint_position, joint_velocity, torque
float64[] limit_margins             # the least distance to each limit: rad, rad/s, Nm (negative when exceeded)
