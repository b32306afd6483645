# The step references of the paper's Exp. 1-3 (Sec. V-C, V-D1). q in rad, t in s.
# q_r = robot.q0 before the first step.
reference:
  joint_steps:
    - {t: 0.5, q: [0.72, 0.21, 0.05, -2.47, -0.07, 2.69, 0.75]}    # qA
    - {t: 3.5, q: [0.18, 0.24, -0.85, -1.64, 0.14, 1.81, 0.85]}    # qB
    - {t: 6.5, q: [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854]}  # back to q0
