name: paper-C
title: Vertex of the manipulated polyhedron on a face of the environment, three environment angles (paper eq. 19)
description: >-
  Spatial vertex-face contact. Unknown: the environment orientation by three angles
  (p1, p2), (p3, p4), (p5, p6) giving the face normal K = (p1 p4 p5 + p2 p6, p2 p4 p5 - p1 p6, p3 p5),
  the vertex position in the gripper (p7, p8, p9) and the face offset (p10). Gripper rotation
  R = Rz(alpha) Ry(beta) Rx(gamma).
sensors: [x, y, z, alpha, beta, gamma]
angles: [alpha, beta, gamma]
parameters: [p1, p2, p3, p4, p5, p6, p7, p8, p9, p10]
equations:
  - "p10 + (p1*p4*p5 + p2*p6)*x + (p2*p4*p5 - p1*p6)*y + (p3*p5)*z + p7*((p1*p4*p5 + p2*p6)*cos(beta)*cos(alpha) + (p2*p4*p5 - p1*p6)*cos(beta)*sin(alpha) - (p3*p5)*sin(beta)) + p8*((p1*p4*p5 + p2*p6)*(cos(alpha)*sin(gamma)*sin(beta) - cos(gamma)*sin(alpha)) + (p2*p4*p5 - p1*p6)*(cos(gamma)*cos(alpha) + sin(gamma)*sin(beta)*sin(alpha)) + (p3*p5)*cos(beta)*sin(gamma)) + p9*((p1*p4*p5 + p2*p6)*(cos(gamma)*cos(alpha)*sin(beta) + sin(gamma)*sin(alpha)) + (p2*p4*p5 - p1*p6)*(-cos(alpha)*sin(gamma) + cos(gamma)*sin(beta)*sin(alpha)) + (p3*p5)*cos(gamma)*cos(beta))"
constraints:
  - "p1**2 + p2**2 - 1"
  - "p3**2 + p4**2 - 1"
  - "p5**2 + p6**2 - 1"
quantities:
  face_normal: ["p1*p4*p5 + p2*p6", "p2*p4*p5 - p1*p6", "p3*p5"]
  vertex_in_gripper: ["p7", "p8", "p9"]
  face_offset: ["p10"]
source: "paper eq. (19), K1-K3 written out"
