# Paper Fig. 3 / Example 4 (fig3-vertex-two-faces.yaml) with a wrist force-torque sensor.  The
# 90-degree rotation of the environment about its front face that maps C' to D (witness 27)
# maps the contact wrench too -- the line of action is the face normal through the same vertex
# -- so the two states stay indistinguishable: force sensing is no remedy here, knowing the
# angle of eq. (28) is.
name: fig3-vertex-two-faces-ft
title: "A vertex on either of two orthogonal faces (paper Fig. 3, Example 4), with a wrist force-torque sensor"
description: >-
  Two vertex-face contact states with the contact point at the same place on the manipulated
  object but on two orthogonal faces of the environment object.
source: "paper Sect. 4.4, Fig. 3, eqs. (23), (24), (27), (28)"
dimension: 3
sensors: [pose, wrench]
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
