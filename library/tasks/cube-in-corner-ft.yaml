# The cube-in-corner task (cube-in-corner.yaml) with a wrist force-torque sensor: the same
# states, contacts and parameters; the sensors are the gripper pose and the wrench.  Each state
# is then its wrench model (the measured wrench lies in the span of the frictionless contact
# wrenches, multipliers eliminated; paper Section 6), and the nested states that pose alone
# cannot tell apart (every state contains the contacts of the states before it) are tested.
name: cube-in-corner-ft
title: "Cube in a corner with a wrist force-torque sensor"
description: >-
  A cube with unknown grasp pushed into a calibrated corner of unknown position, through
  vertex-face, edge-face and face-face contacts with the floor and two walls, sensed by
  the gripper pose and a wrist force-torque sensor.
source: "composed from the catalogue's vertex-face principal contact (paper eq. 23 convention)"
dimension: 3
sensors: [pose, wrench]
states:
  - name: vertex-floor
    title: vertex a on the floor
    contacts:
      - &floor-a
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.a, face: corner.floor}
        fixed: &floor {ce_z: 1, se_z: 0, ce_y: 1, se_y: 0}
        shared: {de: d_floor, vm_x: a_x, vm_y: a_y, vm_z: a_z}
  - name: edge-floor
    title: bottom edge a-b on the floor
    contacts:
      - *floor-a
      - &floor-b
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.b, face: corner.floor}
        fixed: *floor
        shared: {de: d_floor, vm_x: b_x, vm_y: b_y, vm_z: b_z}
  - name: face-floor
    title: bottom face (a, b, d) on the floor
    contacts:
      - *floor-a
      - *floor-b
      - &floor-d
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.d, face: corner.floor}
        fixed: *floor
        shared: {de: d_floor, vm_x: d_x, vm_y: d_y, vm_z: d_z}
  - name: face-floor-edge-wall1
    title: bottom face on the floor, vertical edge a-e on wall 1
    contacts:
      - *floor-a
      - *floor-b
      - *floor-d
      - &wall1-a
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.a, face: corner.wall1}
        fixed: &wall1 {ce_z: 1, se_z: 0, ce_y: 0, se_y: 1}
        shared: {de: d_wall1, vm_x: a_x, vm_y: a_y, vm_z: a_z}
      - &wall1-e
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.e, face: corner.wall1}
        fixed: *wall1
        shared: {de: d_wall1, vm_x: e_x, vm_y: e_y, vm_z: e_z}
  - name: face-floor-edge-wall2
    title: bottom face on the floor, vertical edge a-e on wall 2
    contacts:
      - *floor-a
      - *floor-b
      - *floor-d
      - &wall2-a
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.a, face: corner.wall2}
        fixed: &wall2 {ce_z: 0, se_z: 1, ce_y: 0, se_y: 1}
        shared: {de: d_wall2, vm_x: a_x, vm_y: a_y, vm_z: a_z}
      - &wall2-e
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.e, face: corner.wall2}
        fixed: *wall2
        shared: {de: d_wall2, vm_x: e_x, vm_y: e_y, vm_z: e_z}
  - name: face-floor-face-wall1
    title: bottom face on the floor, side face (a, e, b) on wall 1
    contacts:
      - *floor-a
      - *floor-b
      - *floor-d
      - *wall1-a
      - *wall1-e
      - &wall1-b
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.b, face: corner.wall1}
        fixed: *wall1
        shared: {de: d_wall1, vm_x: b_x, vm_y: b_y, vm_z: b_z}
  - name: face-floor-face-wall2
    title: bottom face on the floor, side face (a, e, d) on wall 2
    contacts:
      - *floor-a
      - *floor-b
      - *floor-d
      - *wall2-a
      - *wall2-e
      - &wall2-d
        model: 3d-vertex-face-env2t-obj0t
        features: {vertex: cube.d, face: corner.wall2}
        fixed: *wall2
        shared: {de: d_wall2, vm_x: d_x, vm_y: d_y, vm_z: d_z}
  - name: three-faces
    title: three face-face contacts (floor, wall 1, wall 2)
    contacts:
      - *floor-a
      - *floor-b
      - *floor-d
      - *wall1-a
      - *wall1-e
      - *wall1-b
      - *wall2-a
      - *wall2-e
      - *wall2-d
transitions:
  - [vertex-floor, edge-floor]
  - [edge-floor, face-floor]
  - [face-floor, face-floor-edge-wall1]
  - [face-floor, face-floor-edge-wall2]
  - [face-floor-edge-wall1, face-floor-face-wall1]
  - [face-floor-edge-wall2, face-floor-face-wall2]
  - [face-floor-face-wall1, three-faces]
  - [face-floor-face-wall2, three-faces]
