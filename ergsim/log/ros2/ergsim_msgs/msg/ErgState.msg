# What one tick of ergsim's explicit reference governor computed (ergsim's /erg/state channel),
# as `ergsim export --ros2` writes it on /ergsim/erg_state. Angles in rad; Delta, the terms and rho
# dimensionless. A value that ergsim left out (not finite, or not computed) is NaN here: a DSM
# term whose prediction diverged (-inf in ergsim), a Delta not computed.

std_msgs/Header header      # stamp: the simulation time of the tick; frame_id: empty
string[] joint_names        # the joints of q_r, q_v, rho_att and rho_rep, joint 1 first
float64[] q_r               # desired reference q_r, rad
float64[] q_v               # applied reference q_v after the update, rad
float64 delta               # dynamic safety margin Delta (eq. 43) of the q_v held before the update
string[] term_names         # the DSM constraints, as ergsim names them
float64[] terms             # kappa_k * margin_k of each, before the max with 0 (negative: a violation predicted)
float64[] rho_att           # attraction term of the navigation field
float64[] rho_rep           # repulsion term of the navigation field
float64 step_fraction       # fraction of the full step T_s * Delta * rho that was applied, 0..1
uint32 predictions          # trajectory predictions run in the tick
