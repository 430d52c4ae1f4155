name: face-on-plane
title: Three vertices of a held face on the plane z = d (ten unknowns)
description: >-
  z - d + e_z . R v_i = 0 for the vertices v1, v2, v3 (gripper frame) of a held face;
  R = Rz(alpha) Ry(beta) Rx(gamma), so e_z . R v = -sin(beta) vx + cos(beta) sin(gamma) vy
  + cos(beta) cos(gamma) vz.
sensors: [x, y, z, alpha, beta, gamma]
angles: [alpha, beta, gamma]
parameters: [d, a1, a2, a3, b1, b2, b3, e1, e2, e3]
equations:
  - "z - d - sin(beta)*a1 + cos(beta)*sin(gamma)*a2 + cos(beta)*cos(gamma)*a3"
  - "z - d - sin(beta)*b1 + cos(beta)*sin(gamma)*b2 + cos(beta)*cos(gamma)*b3"
  - "z - d - sin(beta)*e1 + cos(beta)*sin(gamma)*e2 + cos(beta)*cos(gamma)*e3"
quantities:
  plane_offset: [d]
  vertex_a: [a1, a2, a3]
  vertex_b: [b1, b2, b3]
  vertex_e: [e1, e2, e3]
  face_normal:
    - "(b2 - a2)*(e3 - a3) - (b3 - a3)*(e2 - a2)"
    - "(b3 - a3)*(e1 - a1) - (b1 - a1)*(e3 - a3)"
    - "(b1 - a1)*(e2 - a2) - (b2 - a2)*(e1 - a1)"
