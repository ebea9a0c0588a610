# The heavy-load arm of kr210_r2700.mdh.yaml, for a controller that counts joint 3 from the horizontal
# of joint 2 (FANUC style): q3_model = q2_controller + q3_controller - 90 deg. Every joint column read
# and every joint command written goes through the controller map below.
#
# Convention: T_i = Rz(theta_offset_i + q_i) . Tz(d_i) . Tx(a_i) . Rx(alpha_i) . Ry(beta_i),
# joint i turning about z_(i-1); frame 0 is the base, frame 6 the flange.
#
# Lengths and theta offsets are the paper's Table 2. The paper's printed twists
# mix conventions (in this convention alpha_1 = 0 would make joint 2 parallel to
# joint 1), so the twists are set to give the arm the paper describes: a vertical
# base axis, parallel shoulder and elbow axes (2 and 3, which is why link 2
# carries beta), and a spherical wrist. 350 + 1150 + 1200 = 2700 mm to the wrist
# centre. At q = 0 the upper arm is vertical, the forearm horizontal, and the
# flange origin is at (1765, 0, 1866) mm in the base frame.
#
# Joint limits are in this table's zero. Masses, centres of mass (in the URDF
# link_i frame, the frame that joint i turns) and inertias are ESTIMATES of a
# 210 kg-class arm (about 800 kg moving mass), made from solid cylinders; they
# are good enough for gravity torques, not for dynamics.
name: kr210_r2700_controller
controller_map:
  matrix: [[1, 0, 0, 0, 0, 0], [0, 1, 0, 0, 0, 0], [0, 1, 1, 0, 0, 0], [0, 0, 0, 1, 0, 0], [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, 0, 1]]
  offset: [0, 0, -90, 0, 0, 0]
links:
- joint: joint_1
  theta_offset_deg: 0.0
  d_mm: 675.0
  a_mm: 350.0
  alpha_deg: -90.0
  beta_deg: null
  q_min_deg: -185.0
  q_max_deg: 185.0
  effort_nm: 15000.0
  velocity_deg_s: 105.0
  radius_mm: 260.0
  mass_kg: 320.0
  com_mm: [150.0, 0.0, 400.0]
  inertia_kg_m2: [20.3, 20.3, 14.4, 0.0, 0.0, 0.0]
- joint: joint_2
  theta_offset_deg: -90.0
  d_mm: 0.0
  a_mm: 1150.0
  alpha_deg: 0.0
  beta_deg: 0.0
  q_min_deg: -50.0
  q_max_deg: 85.0
  effort_nm: 15000.0
  velocity_deg_s: 101.0
  radius_mm: 150.0
  mass_kg: 170.0
  com_mm: [0.0, -575.0, 0.0]
  inertia_kg_m2: [19.7, 1.9, 19.7, 0.0, 0.0, 0.0]
- joint: joint_3
  theta_offset_deg: 0.0
  d_mm: 0.0
  a_mm: 41.0
  alpha_deg: -90.0
  beta_deg: null
  q_min_deg: -210.0
  q_max_deg: 78.0
  effort_nm: 10000.0
  velocity_deg_s: 107.0
  radius_mm: 200.0
  mass_kg: 180.0
  com_mm: [20.0, 0.0, 0.0]
  inertia_kg_m2: [3.5, 3.5, 5.6, 0.0, 0.0, 0.0]
- joint: joint_4
  theta_offset_deg: 0.0
  d_mm: 1200.0
  a_mm: 0.0
  alpha_deg: 90.0
  beta_deg: null
  q_min_deg: -350.0
  q_max_deg: 350.0
  effort_nm: 2000.0
  velocity_deg_s: 136.0
  radius_mm: 120.0
  mass_kg: 90.0
  com_mm: [0.0, 0.0, 700.0]
  inertia_kg_m2: [11.1, 11.1, 0.65, 0.0, 0.0, 0.0]
- joint: joint_5
  theta_offset_deg: 0.0
  d_mm: 0.0
  a_mm: 0.0
  alpha_deg: -90.0
  beta_deg: null
  q_min_deg: -122.5
  q_max_deg: 122.5
  effort_nm: 2000.0
  velocity_deg_s: 129.0
  radius_mm: 100.0
  mass_kg: 35.0
  com_mm: [0.0, 0.0, 50.0]
  inertia_kg_m2: [0.35, 0.35, 0.18, 0.0, 0.0, 0.0]
- joint: joint_6
  theta_offset_deg: 180.0
  d_mm: 215.0
  a_mm: 0.0
  alpha_deg: 0.0
  beta_deg: null
  q_min_deg: -350.0
  q_max_deg: 350.0
  effort_nm: 1000.0
  velocity_deg_s: 206.0
  radius_mm: 80.0
  mass_kg: 8.0
  com_mm: [0.0, 0.0, 190.0]
  inertia_kg_m2: [0.015, 0.015, 0.026, 0.0, 0.0, 0.0]
