name: cbf_torque_tuning_identified
description: >
  The torque-level CBF on the identified plant: slower barrier poles and a larger speed margin,
  over the 12 random static scenes of cbf_torque_tuning.yaml.
# Does the torque CBF hold on plant.preset: panda_identified (libfranka's torque filter, rate
# limiter and 1 ms delay, friction, inertial errors) when tuned for it? With its ideal-plant
# defaults (a double pole at 10 1/s, 5 % speed margin) it trips reflexes and, run on past them,
# crosses obstacles (docs/alternatives.md, "On the identified plant"). This sweep tries the
# double poles (2.5, 2.5), (5, 5) and (10, 10) 1/s against speed margins of 5 % and 30 % (the
# share the ERG keeps on this plant), on the scenes of cbf_torque_tuning.yaml (seeds
# 1000-1011, not the comparison's 0-99), with the run stopped at the first reflex as the real
# robot is (robot.halt_on_reflex). 72 cases.
base: ../scenarios/static_table_shelf_capsules.yaml
set:
  safety.method: cbf_torque
  duration: 4.0                 # s, the campaign's
  rates.erg: 100                # Hz (unused by the torque CBF: the clearance log's rate)
  plant.preset: panda_identified
  robot.halt_on_reflex: true    # the real robot stops at its first reflex
  expect: {}
grid:
  safety.cbf_torque.speed_margin: [0.05, 0.3]     # share of the speed limits kept free
zip:
  - # the double poles lambda = 2.5, 5, 10 1/s: alpha1 = 2 lambda, alpha0 = lambda^2
    safety.cbf_torque.alpha1: [5, 10, 20]          # 1/s
    safety.cbf_torque.alpha0: [6.25, 25, 100]      # 1/s²
  - seed: [1000, 1001, 1002, 1003, 1004, 1005, 1006, 1007, 1008, 1009, 1010, 1011]
    robot.q0:
      - [0.1132, 0.3142, -0.1539, -2.3133, 0.1523, 0.8572, -1.1566]
      - [0.5961, -1.4653, -1.6536, -0.6754, -2.2439, 0.8901, 0.6888]
      - [1.3639, 0.4272, 1.4137, -1.8216, -2.4291, 0.5216, 0.9388]
      - [-1.6532, -0.7361, -0.0282, -1.1685, 1.3348, 2.5970, -0.8448]
      - [-2.6426, -1.1190, -1.9141, -1.8694, 0.6389, 2.9698, -1.9829]
      - [-1.8419, 0.4739, 2.0520, -1.8695, 2.2292, 0.4169, -2.1488]
      - [-0.8634, 0.3052, -1.0704, -2.2274, 1.5872, 1.3281, -0.4989]
      - [-2.5100, -1.1656, -2.1293, -0.8341, 1.3662, 3.3732, 2.3159]
      - [-2.5306, 0.9589, 1.8959, -1.6956, -0.1602, 1.3523, 1.7161]
      - [-2.2530, 0.6936, -1.5106, -2.7662, -1.0178, 3.0186, 0.7045]
      - [0.3325, 0.2326, 1.1159, -0.7511, 1.3582, 1.8609, -1.2851]
      - [2.1558, -1.3126, -0.6485, -2.4730, -1.8726, 3.4472, 0.9595]
    reference.joint_steps:
      - [{t: 0.1, q: [0.4980, 0.2648, 0.4968, -1.8420, -0.3122, 0.8560, 0.0069]}]
      - [{t: 0.1, q: [0.0516, -1.3827, -1.6614, -1.0388, -1.2820, 1.2591, 0.2898]}]
      - [{t: 0.1, q: [0.5555, 0.6345, 1.4580, -2.0392, -1.8392, 1.2705, 0.2704]}]
      - [{t: 0.1, q: [-1.1995, -0.2845, 0.2066, -1.4007, 0.6579, 2.5862, -0.2664]}]
      - [{t: 0.1, q: [-2.1342, -1.0442, -1.2904, -1.7573, 0.2701, 2.5228, -1.6503]}]
      - [{t: 0.1, q: [-1.7424, 0.4924, 1.3514, -1.6288, 1.4298, 0.8503, -1.8344]}]
      - [{t: 0.1, q: [-0.7784, 0.4894, -0.2376, -0.9398, 1.4656, 0.6499, -0.2408]}]
      - [{t: 0.1, q: [-1.5164, -0.7955, -0.9649, -0.9371, 1.3966, 2.7785, 1.4353]}]
      - [{t: 0.1, q: [-1.7758, 0.8852, 1.3138, -1.9373, -0.6655, 1.7421, 1.0255]}]
      - [{t: 0.1, q: [-0.9718, 0.8982, -0.9675, -2.0324, -0.3287, 2.7798, 1.0947]}]
      - [{t: 0.1, q: [0.9664, 0.6084, 0.2872, -0.8960, 0.2996, 1.6496, -0.3307]}]
      - [{t: 0.1, q: [1.6419, -1.3027, -0.1087, -2.2112, -1.5556, 2.9272, 0.2441]}]
    obstacles:
      - {cylinders: [{name: cylinder1, delta: 0.01, zeta: 0.1337, p0: [0.4013, 0.3916, 0.2112], p1: [0.4504, 0.1579, 0.6288], radius: 0.0341, kappa: 150}]}
      - {spheres: [{name: sphere0, delta: 0.01, zeta: 0.1081, center: [-0.5696, -0.3995, 0.4427], radius: 0.056, kappa: 150}]}
      - {cylinders: [{name: cylinder2, delta: 0.01, zeta: 0.2375, p0: [-0.1536, 0.5383, 0.3118], p1: [-0.1292, 0.5816, 0.5955], radius: 0.0568, kappa: 150}]}
      - {cylinders: [{name: cylinder0, delta: 0.01, zeta: 0.0725, p0: [0.2635, -0.2373, 1.1549], p1: [-0.073, -0.0998, 0.7623], radius: 0.0443, kappa: 150}]}
      - {boxes: [{name: box0, delta: 0.01, zeta: 0.3872, center: [-0.2151, 0.4359, 0.5607], size: [0.2385, 0.1757, 0.1474], rpy_deg: [64, -20.74, -103.17], kappa: 150}, {name: box1, delta: 0.01, zeta: 0.3872, center: [-0.2015, 0.4693, 0.5529], size: [0.2513, 0.2028, 0.1341], rpy_deg: [87.5, -145.01, 10.48], kappa: 150}]}
      - {boxes: [{name: box0, delta: 0.01, zeta: 0.0885, center: [0.4681, -0.282, 0.5577], size: [0.0677, 0.0761, 0.2985], rpy_deg: [28.24, 109.58, 74.43], kappa: 150}]}
      - {spheres: [{name: sphere0, delta: 0.01, zeta: 0.0374, center: [0.3205, -0.4496, 0.6198], radius: 0.0484, kappa: 150}], cylinders: [{name: cylinder1, delta: 0.01, zeta: 0.0374, p0: [0.1396, -0.4606, 0.6654], p1: [0.2965, -0.643, 0.5283], radius: 0.0524, kappa: 150}]}
      - {walls: [{name: wall2, delta: 0.01, zeta: 0.3398, normal: [-0.7733, -0.1788, 0.6082], d: 0.7413, kappa: 100}], spheres: [{name: sphere1, delta: 0.01, zeta: 0.3398, center: [-0.0806, 0.2117, 0.567], radius: 0.0801, kappa: 150}], boxes: [{name: box0, delta: 0.01, zeta: 0.3398, center: [-0.2999, 0.5601, 0.7869], size: [0.151, 0.2425, 0.1739], rpy_deg: [-8.16, -130.33, -76.48], kappa: 150}]}
      - {spheres: [{name: sphere1, delta: 0.01, zeta: 0.2488, center: [0.4203, -0.4122, 0.3533], radius: 0.0883, kappa: 150}, {name: sphere2, delta: 0.01, zeta: 0.2488, center: [0.3975, -0.3695, 0.417], radius: 0.0815, kappa: 150}]}
      - {spheres: [{name: sphere0, delta: 0.01, zeta: 0.265, center: [-0.2047, -0.5165, 0.2758], radius: 0.0846, kappa: 150}]}
      - {cylinders: [{name: cylinder1, delta: 0.01, zeta: 0.0359, p0: [0.2048, 0.4775, 0.7151], p1: [0.3986, 0.6699, 0.7653], radius: 0.0581, kappa: 150}]}
      - {spheres: [{name: sphere1, delta: 0.01, zeta: 0.1125, center: [-0.0448, -0.0168, 0.8069], radius: 0.052, kappa: 150}]}
metrics:
  - max_violation.wall          # m, the capsules' deepest violation per kind
  - max_violation.sphere
  - max_violation.cylinder
  - max_violation.box
  - max_violation.torque        # Nm, Franka's limits
  - max_violation.joint_position
  - max_violation.joint_velocity
  - max_violation.ee_linear_velocity
  - max_violation.ee_angular_velocity
  - time_to_reach_s             # s, after the step
  - final_error.qr_q            # rad
  - delta_zero_time_s           # s: the filter's infeasible ticks
logs: none
timeout: 900                    # s of wall time per case
