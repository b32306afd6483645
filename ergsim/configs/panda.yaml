# The Franka Emika Panda as the paper used it (Sec. V-A). SI units, angles in rad.
# Included by configs/erg_paper.yaml; scenarios override what they need.
robot:
  # Franka's published limits ("Robot and interface specification").
  limits:
    tau_max: [87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]                  # Nm
    q_min: [-2.8973, -1.7628, -2.8973, -3.0718, -2.8973, -0.0175, -2.8973]  # rad
    q_max: [2.8973, 1.7628, 2.8973, -0.0698, 2.8973, 3.7525, 2.8973]        # rad
    dq_max: [2.175, 2.175, 2.175, 2.175, 2.61, 2.61, 2.61]                # rad/s
    ee_linear_speed_max: 1.7                                              # m/s
    ee_angular_speed_max: 2.5                                             # rad/s
  # PD + gravity compensation gains, eq. (9) ("moderately aggressive", Sec. V-B).
  kp: [120.0, 120.0, 120.0, 100.0, 50.0, 45.0, 15.0]   # Nm/rad
  kd: [8.0, 8.0, 8.0, 5.0, 2.0, 2.0, 1.0]              # Nm s/rad
  # The paper replaced the 0.7 kg Franka Hand by a 2.5 kg mass tied to the flange.
  hand: false
  payload:
    mass: 2.5              # kg
    com: [0.0, 0.0, 0.05]  # m, in the flange frame (panda_link8)
    radius: 0.05           # m: its size, a sphere about the COM (the paper gives none: an assumption that
                           #   covers a 2.5 kg steel block of 8 cm x 6 cm hung below the flange)
  q0: [0.0, -0.7854, 0.0, -2.3562, 0.0, 1.5708, 0.7854]  # rad, Exp. 1's initial configuration
  halt_on_reflex: false    # true: stop at the first reflex, as the real robot does
