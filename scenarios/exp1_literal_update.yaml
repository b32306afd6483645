name: exp1_literal_update
description: >
  Exp. 1 with the paper's law q_v += T_s rho Delta applied as written at 100 Hz (no
  safeguard): at Delta ~ 75 the first 10 ms step moves q_v ~0.7 rad and the commanded torque
  goes beyond tau_max (docs/experiments.md, "The discrete update").
include: [../configs/erg_paper.yaml, ../configs/exp1_reference.yaml]
duration: 10.0        # s
erg: {update: literal}
expect:
  # Measured on this simulator (docs/experiments.md): 14.0 Nm beyond tau_max on joint 6 at t = 0.5 s,
  # joint speed 4.4 rad/s beyond its limit; the references are still reached.
  max_violation:
    torque: {min: 10.0, max: 18.0}          # Nm
    joint_velocity: {min: 3.0, max: 6.0}    # rad/s
    joint_position: 0.0                     # rad
  reflexes: {any_of: [torque]}
  final_error: {qr_q: 0.02}                 # rad
  status: completed
