name: paper-B
title: Edge of the manipulated polygon on a vertex of the environment (paper eq. 13)
description: >-
  Planar edge-vertex contact. Unknown: the manipulated edge orientation in the gripper (q1, q2),
  the environment vertex position in the world (q3, q4) and the edge offset (q5).
sensors: [theta, x, y]
angles: [theta]
parameters: [q1, q2, q3, q4, q5]
equations:
  - "q5 + (q1*q4 - q2*q3 + q2*x - q1*y)*cos(theta) - (q1*q3 + q2*q4 - q1*x - q2*y)*sin(theta)"
constraints:
  - "q1**2 + q2**2 - 1"
quantities:
  edge_normal_in_gripper: ["q2", "-q1"]
  vertex_in_world: ["q3", "q4"]
  edge_offset: ["q5"]
# the line of action of the frictionless contact (paper Section 6): the normal of the
# manipulated edge, turned into the world by the gripper angle, through the environment vertex
wrenches:
  - force: ["q2*cos(theta) + q1*sin(theta)", "q2*sin(theta) - q1*cos(theta)"]
    point: ["q3", "q4"]
source: "paper eq. (13)"
