# Data-level known answers (paper Definitions 1-2), derived by hand; see
# tests/test_data_level.py for how each key is checked.  `coefficient` holds the
# paper's Definition 3/4 answer of the same model or pair, which must not change.
#
# Derivations (s = sensor point on the branch of the contact manifold):
# - paper A/B: F and -F have the same zero set, so (p1, p2, p5) -> -(p1, p2, p5)
#   fits every path: 2 solutions (the edge normal's sign), while F(p) = F(p_hat) as
#   functions only at p = p_hat (Definition 4: global).
# - two vertices (u, w), (u+1, w) on an edge n.x = d: the object slides along the
#   edge at a fixed angle, so the path fixes n (up to sign, with d) and one relation
#   n.R v - d = const of (d, u, w): 5 parameters - 1 circle - 2 = dimension 2.
# - three vertices of a face on z = d: along the branch (beta, gamma, z fixed) each
#   equation is a constant; 3 conditions on 10 unknowns: dimension 7; the plane of
#   the three vertices (its normal, a direction) is fixed, the vertices slide in it.
# - a vertex in the corner of two unknown edges: the gripper rotates about the
#   vertex, so t + R v = C fixes v and C (4 conditions); the two normals through C
#   stay free: 8 - 2 circles - 4 = dimension 2.
# - paper C: the rotation about the face normal is free (dimension 1), the vertex
#   p7..p9 is identifiable; C', D: 2 coefficient solutions (equal orientations), and
#   F -> -F doubles them at the data level: 4.
identify:
  - id: paper-A
    model: library/paper/A.yaml
    coefficient: {verdict: globally_identifiable, solutions: 1}
    data: {verdict: locally_identifiable, solutions: 2, dimension: 0,
           parameters: {p1: locally_identifiable, p2: locally_identifiable,
                        p3: globally_identifiable, p4: globally_identifiable,
                        p5: locally_identifiable},
           quantities: {edge_normal: locally_identifiable, vertex_in_gripper: globally_identifiable},
           directions: {edge_normal: identifiable},
           symmetry: {p1: -p1, p2: -p2, p5: -p5}, agrees: false, reason: same zero set}
  - id: paper-B
    model: library/paper/B.yaml
    coefficient: {verdict: globally_identifiable, solutions: 1}
    data: {verdict: locally_identifiable, solutions: 2, dimension: 0,
           symmetry: {q1: -q1, q2: -q2, q5: -q5}, agrees: false}
  - id: paper-C
    model: library/paper/C.yaml
    coefficient: {verdict: unidentifiable, dimension: 1}
    data: {verdict: unidentifiable, dimension: 1, manifold_dimension: 5,
           parameters: {p7: globally_identifiable, p8: globally_identifiable,
                        p9: globally_identifiable, p1: unidentifiable},
           quantities: {vertex_in_gripper: globally_identifiable, face_normal: locally_identifiable},
           directions: {face_normal: identifiable}, agrees: true}
  - id: paper-Cprime
    model: library/paper/Cprime.yaml
    coefficient: {verdict: locally_identifiable, solutions: 2}
    data: {verdict: locally_identifiable, solutions: 4, dimension: 0, agrees: false,
           quantities: {vertex_in_gripper: globally_identifiable}}
  - id: paper-D
    model: library/paper/D.yaml
    coefficient: {verdict: locally_identifiable, solutions: 2}
    data: {verdict: locally_identifiable, solutions: 4, dimension: 0, agrees: false}
  - id: two-vertices-on-an-edge
    model: tests/data/data_level/two-vertices-edge.yaml
    coefficient: {verdict: globally_identifiable, solutions: 1}
    data: {verdict: unidentifiable, dimension: 2, manifold_dimension: 1,
           quantities: {edge_normal: locally_identifiable, vertex: unidentifiable,
                        edge_offset: unidentifiable},
           free_directions: 2, agrees: false, reason: never observed apart}
  - id: face-on-plane
    model: tests/data/data_level/face-on-plane.yaml
    coefficient: {verdict: globally_identifiable, solutions: 1}
    data: {verdict: unidentifiable, dimension: 7, manifold_dimension: 3,
           quantities: {vertex_a: unidentifiable, plane_offset: unidentifiable},
           directions: {face_normal: identifiable, vertex_a: not identifiable},
           free_directions: 7, agrees: false, reason: never observed apart}
  - id: vertex-in-corner
    model: tests/data/data_level/vertex-in-corner.yaml
    coefficient: {verdict: globally_identifiable, solutions: 1}
    data: {verdict: unidentifiable, dimension: 2,
           parameters: {u: globally_identifiable, w: globally_identifiable,
                        c1: globally_identifiable, c2: globally_identifiable,
                        n1: unidentifiable, m1: unidentifiable},
           quantities: {corner: globally_identifiable, vertex: globally_identifiable,
                        normal_1: unidentifiable, normal_2: unidentifiable}}
  - id: face-face-formation-real-branch
    # a face held flat on a face of unknown normal (catalogue): no smooth rational point exists
    # and the zero set splits over Q (the face either way up); the branch through a real point
    # gives the plane (normal 2, offset 1 combination): 6 unknowns - 3 = dimension 3
    model: library/principal_contacts/3d-face-face-env2t-obj0t.yaml
    coefficient: {verdict: locally_identifiable, solutions: 2}
    data: {verdict: unidentifiable, dimension: 3, manifold_dimension: 3,
           method: observable space of the branch through a real point, agrees: false,
           reason: never observed apart}
  - id: finite-constraint-set
    model: tests/data/data_level/finite-constraint.yaml
    coefficient: {verdict: globally_identifiable, solutions: 1}
    data: {verdict: locally_identifiable, solutions: 2, symmetry: {p1: -p1, p2: -p2}}
distinguish:
  - id: F-vs-2F
    a: library/paper/A.yaml
    b: tests/data/data_level/paper-A-doubled.yaml
    coefficient: {verdict: distinguishable}
    data: {verdict: indistinguishable, directions: {a_to_b: witness, b_to_a: witness},
           agrees: false}
  - id: F-vs-minus-F
    a: library/paper/A.yaml
    b: tests/data/data_level/paper-A-negated.yaml
    coefficient: {verdict: indistinguishable}
    data: {verdict: indistinguishable, directions: {a_to_b: witness, b_to_a: witness}}
  - id: paper-A-vs-B
    a: library/paper/A.yaml
    b: library/paper/B.yaml
    coefficient: {verdict: distinguishable}
    data: {verdict: distinguishable, directions: {a_to_b: contradiction, b_to_a: contradiction}}
  - id: paper-Cprime-vs-D
    a: library/paper/Cprime.yaml
    b: library/paper/D.yaml
    coefficient: {verdict: indistinguishable}
    data: {verdict: indistinguishable, directions: {a_to_b: witness, b_to_a: witness},
           witness: {q1: p1, q2: p2, q3: p4, q4: -p3, q7: p7, q8: p8, q9: p9}}
  - id: paper-Cprime-vs-D-given-eq28
    a: library/paper/Cprime.yaml
    b: library/paper/D.yaml
    given: "p3=q3,p4=q4"
    coefficient: {verdict: distinguishable}
    data: {verdict: distinguishable, directions: {a_to_b: contradiction, b_to_a: contradiction}}
  - id: A-vs-A-rotated-normal
    a: library/paper/A.yaml
    b: tests/data/data_level/paper-A-rotated.yaml
    coefficient: {verdict: indistinguishable,
                  witness: {q1: 3/5*p1 + 4/5*p2, q2: -4/5*p1 + 3/5*p2, q3: p3, q4: p4, q5: p5}}
    data: {verdict: indistinguishable,
           witness: {q1: 3/5*p1 + 4/5*p2, q2: -4/5*p1 + 3/5*p2, q3: p3, q4: p4, q5: p5}}
  - id: shifted-offset
    a: tests/data/data_level/line-p.yaml
    b: tests/data/data_level/line-q-shifted.yaml
    coefficient: {verdict: indistinguishable, witness: {q1: p1, q2: p2 - 3}}
    data: {verdict: indistinguishable, witness: {q1: p1, q2: p2 - 3}}
