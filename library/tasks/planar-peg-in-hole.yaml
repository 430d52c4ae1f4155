# Planar peg-in-hole with a rectangular peg held in the gripper (paper Fig. 1 and Example 1).
# The peg enters the hole tilted and shifted to the right:
#   one-point-corner  the peg's bottom-right corner touches the hole's right wall (vertex-edge, A)
#   one-point-side    the hole's left top corner touches the peg's left side (edge-vertex, B)
#   two-point         both at once (A + B): the wedged two-point contact
#   line              the peg's right side lies flat on the right wall: its bottom-right and
#                     top-right corners both on the wall edge (A + A sharing the wall)
# Everything is unknown: the wall (p1, p2 = cos, sin of its normal; p5 its offset), the corners in
# the gripper (p3, p4), the peg side in the gripper (q1, q2, q5) and the hole corner (q3, q4).
# Shared task parameters name the same physical feature in every state.
name: planar-peg-in-hole
title: "Planar peg-in-hole: one-point, two-point and line contacts (paper Fig. 1, Example 1)"
description: >-
  A rectangular peg inserted into a hole: vertex-edge and edge-vertex principal contacts
  (models A and B of the paper) alone, the two-point contact of both, and the line contact of
  the peg's side on the hole's wall.
source: "paper Sect. 2 and 4.1, Fig. 1, eqs. (12), (13)"
dimension: 2
states:
  - name: one-point-corner
    title: peg corner on the hole's right wall
    contacts:
      - model: paper-A
        features: {vertex: peg.bottom-right, edge: hole.right-wall}
        shared: &corner-on-wall {p1: wall_c, p2: wall_s, p5: wall_d, p3: br_x, p4: br_y}
  - name: one-point-side
    title: hole corner on the peg's left side
    contacts:
      - model: paper-B
        features: {edge: peg.left-side, vertex: hole.left-corner}
        shared: &side-on-corner {q1: side_c, q2: side_s, q5: side_d, q3: corner_x, q4: corner_y}
  - name: two-point
    title: peg corner on the right wall and hole corner on the peg's left side
    contacts:
      - model: paper-A
        features: {vertex: peg.bottom-right, edge: hole.right-wall}
        shared: *corner-on-wall
      - model: paper-B
        features: {edge: peg.left-side, vertex: hole.left-corner}
        shared: *side-on-corner
  - name: line
    title: peg's right side flat on the right wall
    contacts:
      - model: paper-A
        features: {vertex: peg.bottom-right, edge: hole.right-wall}
        shared: *corner-on-wall
      - model: paper-A
        features: {vertex: peg.top-right, edge: hole.right-wall}
        shared: {p1: wall_c, p2: wall_s, p5: wall_d, p3: tr_x, p4: tr_y}
transitions:
  - [one-point-corner, two-point]
  - [one-point-side, two-point]
  - [two-point, one-point-corner]
  - [one-point-corner, line]
  - [line, one-point-corner]
