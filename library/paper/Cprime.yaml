name: paper-Cprime
title: Vertex-face contact with the environment orientation reduced to two angles (paper eq. 23)
description: >-
  Model C with p5 = 1, p6 = 0: the rotation about the face normal is dropped. Unknown: two
  environment angles (p1, p2), (p3, p4) giving the face normal (p1 p4, p2 p4, p3), the vertex in the
  gripper (p7, p8, p9) and the face offset (p10).
sensors: [x, y, z, alpha, beta, gamma]
angles: [alpha, beta, gamma]
parameters: [p1, p2, p3, p4, p7, p8, p9, p10]
equations:
  - "p10 + (p1*p4)*x + (p2*p4)*y + (p3)*z + p7*((p1*p4)*cos(beta)*cos(alpha) + (p2*p4)*cos(beta)*sin(alpha) - (p3)*sin(beta)) + p8*((p1*p4)*(cos(alpha)*sin(gamma)*sin(beta) - cos(gamma)*sin(alpha)) + (p2*p4)*(cos(gamma)*cos(alpha) + sin(gamma)*sin(beta)*sin(alpha)) + (p3)*cos(beta)*sin(gamma)) + p9*((p1*p4)*(cos(gamma)*cos(alpha)*sin(beta) + sin(gamma)*sin(alpha)) + (p2*p4)*(-cos(alpha)*sin(gamma) + cos(gamma)*sin(beta)*sin(alpha)) + (p3)*cos(gamma)*cos(beta))"
constraints:
  - "p1**2 + p2**2 - 1"
  - "p3**2 + p4**2 - 1"
quantities:
  face_normal: ["p1*p4", "p2*p4", "p3"]
  vertex_in_gripper: ["p7", "p8", "p9"]
  face_offset: ["p10"]
# the line of action of the frictionless contact (paper Section 6): the face normal through
# the vertex, both in the world frame (the vertex mapped by the gripper pose, eq. 19)
wrenches:
  - force: ["p1*p4", "p2*p4", "p3"]
    point:
      - "p7*cos(alpha)*cos(beta) + p8*(-sin(alpha)*cos(gamma) + sin(beta)*sin(gamma)*cos(alpha)) + p9*(sin(alpha)*sin(gamma) + sin(beta)*cos(alpha)*cos(gamma)) + x"
      - "p7*sin(alpha)*cos(beta) + p8*(sin(alpha)*sin(beta)*sin(gamma) + cos(alpha)*cos(gamma)) + p9*(sin(alpha)*sin(beta)*cos(gamma) - sin(gamma)*cos(alpha)) + y"
      - "-p7*sin(beta) + p8*sin(gamma)*cos(beta) + p9*cos(beta)*cos(gamma) + z"
source: "paper eq. (23)"
