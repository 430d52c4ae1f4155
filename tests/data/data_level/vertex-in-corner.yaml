name: vertex-in-corner
title: A held vertex in the corner of two unknown edges
description: >-
  n . (t + R v - C) = 0 and m . (t + R v - C) = 0: the vertex v (gripper frame) on two edges
  with unknown normals n, m through the unknown corner point C.
sensors: [theta, x, y]
angles: [theta]
parameters: [n1, n2, m1, m2, c1, c2, u, w]
equations:
  - "n1*(x + cos(theta)*u - sin(theta)*w - c1) + n2*(y + sin(theta)*u + cos(theta)*w - c2)"
  - "m1*(x + cos(theta)*u - sin(theta)*w - c1) + m2*(y + sin(theta)*u + cos(theta)*w - c2)"
constraints:
  - "n1**2 + n2**2 - 1"
  - "m1**2 + m2**2 - 1"
quantities:
  corner: [c1, c2]
  vertex: [u, w]
  normal_1: [n1, n2]
  normal_2: [m1, m2]
