# A square peg (half-width 1, length 4) held in the gripper with an unknown grasp -- two angles
# (Rz Ry of the peg frame in the gripper) and a position -- is inserted into a square hole
# (half-width 2) whose pose is unknown: its position and its yaw.  Every contact is the
# catalogue's vertex-face principal contact with both poses unknown (3d-vertex-face-env3t-obj2t):
# the pose of the peg in the gripper and the yaw and position of the hole are shared by every
# contact; each face of the hole is the environment face turned by fixed y and x angles
# (bottom: none; wall 1 at x = +2 in the hole frame, inward normal -x: y angle -90 degrees;
# wall 2 at y = +2, inward normal -y: x angle +90 degrees), so the hole's yaw is the z angle
# of every face.  The peg's vertices are known geometry in the peg frame (origin at the centre
# of its bottom face): a (1, 1, 0), b (1, -1, 0), c (-1, -1, 0), d (-1, 1, 0) at the bottom,
# e (1, 1, 4) above a.
#   vertex-face -> edge-face -> face-face on the bottom, then the peg's side face (a, b, e) on
#   wall 1 (two face-face contacts), and the peg seated: its side face (a, d, e) on wall 2 too.
# Twelve task unknowns (with three unit circles): the numbers of real spatial tasks.
name: peg-in-hole-3d
title: "Square peg into a square hole: vertex-face, edge-face, face-face, two faces, seated"
description: >-
  A square peg with an unknown grasp (two angles and a position in the gripper) inserted into
  a square hole of unknown position and yaw, through vertex-face, edge-face and face-face
  contacts with the hole bottom, a second face-face contact with one wall and the peg seated
  against two walls.
source: "composed from the catalogue's vertex-face principal contact with both poses unknown"
dimension: 3
states:
  - name: vertex-bottom
    title: vertex a on the hole bottom
    contacts:
      - &bottom-a
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.a, face: hole.bottom}
        fixed: {ce_y: 1, se_y: 0, ce_x: 1, se_x: 0, de: 0, vm_x: 1, vm_y: 1, vm_z: 0}
        shared: &pose {ce_z: c_yaw, se_z: s_yaw, te_x: hole_x, te_y: hole_y, te_z: hole_z,
                       cm_z: c_gz, sm_z: s_gz, cm_y: c_gy, sm_y: s_gy,
                       tm_x: grasp_x, tm_y: grasp_y, tm_z: grasp_z}
  - name: edge-bottom
    title: bottom edge a-b on the hole bottom
    contacts:
      - *bottom-a
      - &bottom-b
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.b, face: hole.bottom}
        fixed: {ce_y: 1, se_y: 0, ce_x: 1, se_x: 0, de: 0, vm_x: 1, vm_y: -1, vm_z: 0}
        shared: *pose
  - name: face-bottom
    title: bottom face (a, b, c) on the hole bottom
    contacts:
      - *bottom-a
      - *bottom-b
      - &bottom-c
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.c, face: hole.bottom}
        fixed: {ce_y: 1, se_y: 0, ce_x: 1, se_x: 0, de: 0, vm_x: -1, vm_y: -1, vm_z: 0}
        shared: *pose
  - name: two-faces
    title: bottom face on the hole bottom, side face (a, b, e) on wall 1
    contacts:
      - *bottom-a
      - *bottom-b
      - *bottom-c
      - &wall1-a
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.a, face: hole.wall1}
        fixed: {ce_y: 0, se_y: -1, ce_x: 1, se_x: 0, de: 2, vm_x: 1, vm_y: 1, vm_z: 0}
        shared: *pose
      - &wall1-b
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.b, face: hole.wall1}
        fixed: {ce_y: 0, se_y: -1, ce_x: 1, se_x: 0, de: 2, vm_x: 1, vm_y: -1, vm_z: 0}
        shared: *pose
      - &wall1-e
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.e, face: hole.wall1}
        fixed: {ce_y: 0, se_y: -1, ce_x: 1, se_x: 0, de: 2, vm_x: 1, vm_y: 1, vm_z: 4}
        shared: *pose
  - name: seated
    title: the peg seated, side faces (a, b, e) on wall 1 and (a, d, e) on wall 2
    contacts:
      - *bottom-a
      - *bottom-b
      - *bottom-c
      - *wall1-a
      - *wall1-b
      - *wall1-e
      - &wall2-a
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.a, face: hole.wall2}
        fixed: {ce_y: 1, se_y: 0, ce_x: 0, se_x: 1, de: 2, vm_x: 1, vm_y: 1, vm_z: 0}
        shared: *pose
      - &wall2-d
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.d, face: hole.wall2}
        fixed: {ce_y: 1, se_y: 0, ce_x: 0, se_x: 1, de: 2, vm_x: -1, vm_y: 1, vm_z: 0}
        shared: *pose
      - &wall2-e
        model: 3d-vertex-face-env3t-obj2t
        features: {vertex: peg.e, face: hole.wall2}
        fixed: {ce_y: 1, se_y: 0, ce_x: 0, se_x: 1, de: 2, vm_x: 1, vm_y: 1, vm_z: 4}
        shared: *pose
transitions:
  - [vertex-bottom, edge-bottom]
  - [edge-bottom, face-bottom]
  - [face-bottom, two-faces]
  - [two-faces, seated]
