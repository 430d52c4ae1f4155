name: paper-D
title: Vertex on the orthogonal environment face (paper eq. 24)
description: >-
  The same vertex on the face orthogonal to the one of model C'. Unknown: two environment angles
  (q1, q2), (q3, q4) giving the face normal (q1 q3, q2 q3, -q4), the vertex in the gripper
  (q7, q8, q9) and the face offset (q10).
sensors: [x, y, z, alpha, beta, gamma]
angles: [alpha, beta, gamma]
parameters: [q1, q2, q3, q4, q7, q8, q9, q10]
equations:
  - "q10 + (q1*q3)*x + (q2*q3)*y + (-q4)*z + q7*((q1*q3)*cos(beta)*cos(alpha) + (q2*q3)*cos(beta)*sin(alpha) - (-q4)*sin(beta)) + q8*((q1*q3)*(cos(alpha)*sin(gamma)*sin(beta) - cos(gamma)*sin(alpha)) + (q2*q3)*(cos(gamma)*cos(alpha) + sin(gamma)*sin(beta)*sin(alpha)) + (-q4)*cos(beta)*sin(gamma)) + q9*((q1*q3)*(cos(gamma)*cos(alpha)*sin(beta) + sin(gamma)*sin(alpha)) + (q2*q3)*(-cos(alpha)*sin(gamma) + cos(gamma)*sin(beta)*sin(alpha)) + (-q4)*cos(gamma)*cos(beta))"
constraints:
  - "q1**2 + q2**2 - 1"
  - "q3**2 + q4**2 - 1"
quantities:
  face_normal: ["q1*q3", "q2*q3", "-q4"]
  vertex_in_gripper: ["q7", "q8", "q9"]
  face_offset: ["q10"]
# the line of action of the frictionless contact (paper Section 6): the face normal through
# the vertex, both in the world frame (the vertex mapped by the gripper pose, eq. 19)
wrenches:
  - force: ["q1*q3", "q2*q3", "-q4"]
    point:
      - "q7*cos(alpha)*cos(beta) + q8*(-sin(alpha)*cos(gamma) + sin(beta)*sin(gamma)*cos(alpha)) + q9*(sin(alpha)*sin(gamma) + sin(beta)*cos(alpha)*cos(gamma)) + x"
      - "q7*sin(alpha)*cos(beta) + q8*(sin(alpha)*sin(beta)*sin(gamma) + cos(alpha)*cos(gamma)) + q9*(sin(alpha)*sin(beta)*cos(gamma) - sin(gamma)*cos(alpha)) + y"
      - "-q7*sin(beta) + q8*sin(gamma)*cos(beta) + q9*cos(beta)*cos(gamma) + z"
source: "paper eq. (24)"
