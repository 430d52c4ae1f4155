# The paper's Fig. 3 (Example 4): one vertex of the manipulated object on either of two orthogonal
# faces of the environment object, models C' (eq. 23) and D (eq. 24).  Both contacts involve the
# same vertex (its position in the gripper, p7-p9 / q7-q9, is the same quantity) and the same
# environment rotation theta about the normal of the front face (p3, p4 = q3, q4 = cos, sin theta,
# eq. 28).  As they stand the two states are indistinguishable (eq. 27); with theta known they
# are distinguishable (eq. 28).
name: fig3-vertex-two-faces
title: "A vertex on either of two orthogonal faces (paper Fig. 3, Example 4)"
description: >-
  Two vertex-face contact states with the contact point at the same place on the manipulated
  object but on two orthogonal faces of the environment object.
source: "paper Sect. 4.4, Fig. 3, eqs. (23), (24), (27), (28)"
dimension: 3
states:
  - name: front-face
    title: the vertex on the front face (model C')
    contacts:
      - model: paper-Cprime
        features: {vertex: object.v, face: environment.front}
        shared: {p3: cos_theta, p4: sin_theta, p7: v_x, p8: v_y, p9: v_z}
  - name: side-face
    title: the vertex on the orthogonal face (model D)
    contacts:
      - model: paper-D
        features: {vertex: object.v, face: environment.side}
        shared: {q3: cos_theta, q4: sin_theta, q7: v_x, q8: v_y, q9: v_z}
transitions:
  - [front-face, side-face]
  - [side-face, front-face]
