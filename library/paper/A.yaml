name: paper-A
title: Vertex of the manipulated polygon on an edge of the environment (paper eq. 12)
description: >-
  Planar vertex-edge contact. Unknown: the environment edge orientation (p1, p2 = cos, sin),
  the vertex position in the gripper frame (p3, p4) and the edge offset along its normal (p5).
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2, p3, p4, p5]
equations:
  - "p5 + (p2*p3 - p1*p4)*cos(theta) - (p1*p3 + p2*p4)*sin(theta) + p2*x - p1*y"
constraints:
  - "p1**2 + p2**2 - 1"
quantities:
  edge_normal: ["p2", "-p1"]
  vertex_in_gripper: ["p3", "p4"]
  edge_offset: ["p5"]
# the line of action of the frictionless contact (paper Section 6): the edge normal through the
# vertex, both in the world frame (the vertex mapped by the gripper pose)
wrenches:
  - force: ["p2", "-p1"]
    point: ["x + p3*cos(theta) - p4*sin(theta)", "y + p3*sin(theta) + p4*cos(theta)"]
source: "paper eq. (12)"
