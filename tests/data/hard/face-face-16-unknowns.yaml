# 3d-face-face-env2t-obj3t with its known parameters made unknown (issue 15: budgets).
name: face-face-16-unknowns
title: Face-face formation with every parameter unknown (16 unknowns; test fixture)
description: 'The catalogue model 3d-face-face-env2t-obj3t with its known vertex positions vm2_x and vm3_y
  made unknown: 16 unknowns (issue 15''s budget fixture).'
sensors:
- x
- y
- z
- alpha
- beta
- gamma
angles:
- alpha
- beta
- gamma
parameters:
- ce_z
- se_z
- ce_y
- se_y
- de
- cm_z
- sm_z
- cm_y
- sm_y
- cm_x
- sm_x
- tm_x
- tm_y
- tm_z
- vm2_x
- vm3_y
equations:
- ce_y*z + ce_z*se_y*x + de + se_y*se_z*y + tm_x*(-ce_y*sin(beta) + ce_z*se_y*cos(alpha)*cos(beta) + se_y*se_z*sin(alpha)*cos(beta))
  + tm_y*(ce_y*sin(gamma)*cos(beta) - ce_z*se_y*sin(alpha)*cos(gamma) + ce_z*se_y*sin(beta)*sin(gamma)*cos(alpha)
  + se_y*se_z*sin(alpha)*sin(beta)*sin(gamma) + se_y*se_z*cos(alpha)*cos(gamma)) + tm_z*(ce_y*cos(beta)*cos(gamma)
  + ce_z*se_y*sin(alpha)*sin(gamma) + ce_z*se_y*sin(beta)*cos(alpha)*cos(gamma) + se_y*se_z*sin(alpha)*sin(beta)*cos(gamma)
  - se_y*se_z*sin(gamma)*cos(alpha))
- ce_y*z + ce_z*se_y*x + de + se_y*se_z*y + tm_x*(-ce_y*sin(beta) + ce_z*se_y*cos(alpha)*cos(beta) + se_y*se_z*sin(alpha)*cos(beta))
  + tm_y*(ce_y*sin(gamma)*cos(beta) - ce_z*se_y*sin(alpha)*cos(gamma) + ce_z*se_y*sin(beta)*sin(gamma)*cos(alpha)
  + se_y*se_z*sin(alpha)*sin(beta)*sin(gamma) + se_y*se_z*cos(alpha)*cos(gamma)) + tm_z*(ce_y*cos(beta)*cos(gamma)
  + ce_z*se_y*sin(alpha)*sin(gamma) + ce_z*se_y*sin(beta)*cos(alpha)*cos(gamma) + se_y*se_z*sin(alpha)*sin(beta)*cos(gamma)
  - se_y*se_z*sin(gamma)*cos(alpha)) + vm2_x*(-ce_y*cm_y*cm_z*sin(beta) + ce_y*cm_y*sm_z*sin(gamma)*cos(beta)
  - ce_y*sm_y*cos(beta)*cos(gamma) + ce_z*cm_y*cm_z*se_y*cos(alpha)*cos(beta) - ce_z*cm_y*se_y*sm_z*sin(alpha)*cos(gamma)
  + ce_z*cm_y*se_y*sm_z*sin(beta)*sin(gamma)*cos(alpha) - ce_z*se_y*sm_y*sin(alpha)*sin(gamma) - ce_z*se_y*sm_y*sin(beta)*cos(alpha)*cos(gamma)
  + cm_y*cm_z*se_y*se_z*sin(alpha)*cos(beta) + cm_y*se_y*se_z*sm_z*sin(alpha)*sin(beta)*sin(gamma) + cm_y*se_y*se_z*sm_z*cos(alpha)*cos(gamma)
  - se_y*se_z*sm_y*sin(alpha)*sin(beta)*cos(gamma) + se_y*se_z*sm_y*sin(gamma)*cos(alpha))
- ce_y*z + ce_z*se_y*x + de + se_y*se_z*y + tm_x*(-ce_y*sin(beta) + ce_z*se_y*cos(alpha)*cos(beta) + se_y*se_z*sin(alpha)*cos(beta))
  + tm_y*(ce_y*sin(gamma)*cos(beta) - ce_z*se_y*sin(alpha)*cos(gamma) + ce_z*se_y*sin(beta)*sin(gamma)*cos(alpha)
  + se_y*se_z*sin(alpha)*sin(beta)*sin(gamma) + se_y*se_z*cos(alpha)*cos(gamma)) + tm_z*(ce_y*cos(beta)*cos(gamma)
  + ce_z*se_y*sin(alpha)*sin(gamma) + ce_z*se_y*sin(beta)*cos(alpha)*cos(gamma) + se_y*se_z*sin(alpha)*sin(beta)*cos(gamma)
  - se_y*se_z*sin(gamma)*cos(alpha)) + vm3_y*(ce_y*cm_x*cm_z*sin(gamma)*cos(beta) + ce_y*cm_x*sm_z*sin(beta)
  + ce_y*cm_y*sm_x*cos(beta)*cos(gamma) - ce_y*cm_z*sm_x*sm_y*sin(beta) + ce_y*sm_x*sm_y*sm_z*sin(gamma)*cos(beta)
  - ce_z*cm_x*cm_z*se_y*sin(alpha)*cos(gamma) + ce_z*cm_x*cm_z*se_y*sin(beta)*sin(gamma)*cos(alpha) -
  ce_z*cm_x*se_y*sm_z*cos(alpha)*cos(beta) + ce_z*cm_y*se_y*sm_x*sin(alpha)*sin(gamma) + ce_z*cm_y*se_y*sm_x*sin(beta)*cos(alpha)*cos(gamma)
  + ce_z*cm_z*se_y*sm_x*sm_y*cos(alpha)*cos(beta) - ce_z*se_y*sm_x*sm_y*sm_z*sin(alpha)*cos(gamma) + ce_z*se_y*sm_x*sm_y*sm_z*sin(beta)*sin(gamma)*cos(alpha)
  + cm_x*cm_z*se_y*se_z*sin(alpha)*sin(beta)*sin(gamma) + cm_x*cm_z*se_y*se_z*cos(alpha)*cos(gamma) -
  cm_x*se_y*se_z*sm_z*sin(alpha)*cos(beta) + cm_y*se_y*se_z*sm_x*sin(alpha)*sin(beta)*cos(gamma) - cm_y*se_y*se_z*sm_x*sin(gamma)*cos(alpha)
  + cm_z*se_y*se_z*sm_x*sm_y*sin(alpha)*cos(beta) + se_y*se_z*sm_x*sm_y*sm_z*sin(alpha)*sin(beta)*sin(gamma)
  + se_y*se_z*sm_x*sm_y*sm_z*cos(alpha)*cos(gamma))
constraints:
- ce_z**2 + se_z**2 - 1
- ce_y**2 + se_y**2 - 1
- cm_z**2 + sm_z**2 - 1
- cm_y**2 + sm_y**2 - 1
- cm_x**2 + sm_x**2 - 1
quantities:
  env_face_normal_in_world:
  - ce_z*se_y
  - se_y*se_z
  - ce_y
  env_face_offset:
  - de
  obj_vertex1_in_gripper:
  - tm_x
  - tm_y
  - tm_z
  obj_vertex2_in_gripper:
  - cm_y*cm_z*vm2_x + tm_x
  - cm_y*sm_z*vm2_x + tm_y
  - -sm_y*vm2_x + tm_z
  obj_vertex3_in_gripper:
  - -cm_x*sm_z*vm3_y + cm_z*sm_x*sm_y*vm3_y + tm_x
  - cm_x*cm_z*vm3_y + sm_x*sm_y*sm_z*vm3_y + tm_y
  - cm_y*sm_x*vm3_y + tm_z
source: 'Derived by cas_plugin.geometry from the closure equation (2) projected on the contact normal
  (3). Conventions: gripper rotation R(theta) (planar) and Rz(alpha) Ry(beta) Rx(gamma) (eq. 19); object
  and environment rotations use the same Z-Y-X composition (guessed; it reproduces K1-K3 of eq. 19 with
  the face normal along the environment z axis); planar edge normal = edge direction turned by -90 degrees
  (from eqs. 12-13); an edge/face offset parameter is the feature''s term in eps.n, -n.c on the environment
  and +n.c on the manipulated object (guessed: the only sign convention under which eqs. 12 and 13 both
  hold as printed).'
