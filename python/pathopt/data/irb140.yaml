# pathopt robot file: the ABB IRB140 (example; loads to the same arm as the preset "irb140").
#
# The paper's Table 2 read as modified (Craig 1989) DH: row i holds alpha_{i-1}, a_{i-1}, d_i and
# the joint offset theta_i, T_i = Rx(alpha_{i-1}) Tx(a_{i-1}) Rz(q_i + theta_i) Tz(d_i).
# With convention: standard a row is T_i = Rz(q_i + theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
# The TCP is the origin of the last frame (ABB's tool0).
#
# Keys (all required unless marked optional; no other keys are allowed):
#   name        robot name
#   description (optional) free text
#   convention  standard | modified
#   units       length: mm | m, angle: deg | rad -- applies to every number below
#   joints      one entry per revolute joint, joints[0] is joint 1 (q1):
#               a, alpha, d, theta: the DH row (lengths, angles)
#               lower, upper: joint limits (angles), lower < upper
#               max_velocity (optional, for every joint or none): axis speed (angle per second)
#               max_acceleration (optional, for every joint or none, only with max_velocity):
#                 axis acceleration (angle per second squared, e.g. deg/s^2)
# Joint limits and speeds: ABB IRB140 product specification 3HAC041346. ABB publishes no axis
# accelerations for the IRB140, so this file gives none: they are then assumed 5 x speed per
# second (e.g. 1000 deg/s^2 for axis 1), and Robot.acceleration_assumed is true.
name: irb140
description: ABB IRB140, Table 2 of the paper read as modified DH (the real arm)
convention: modified
units: {length: mm, angle: deg}
joints:
  - {a: 0,   alpha: 0,   d: 352, theta: 0,   lower: -180, upper: 180, max_velocity: 200}
  - {a: 70,  alpha: -90, d: 0,   theta: -90, lower: -90,  upper: 110, max_velocity: 200}
  - {a: 360, alpha: 0,   d: 0,   theta: 0,   lower: -230, upper: 50,  max_velocity: 260}
  - {a: 0,   alpha: -90, d: 380, theta: 0,   lower: -200, upper: 200, max_velocity: 360}
  - {a: 0,   alpha: 90,  d: 0,   theta: 0,   lower: -115, upper: 115, max_velocity: 360}
  - {a: 0,   alpha: -90, d: 65,  theta: 180, lower: -400, upper: 400, max_velocity: 450}
