# Known answers of the paper (Examples 1-4, Tables 1-2), read by tests/test_known_answers.py.
#
# Entry keys:  id, check (identify | distinguish), model (path from the repository root, or an
# inline model mapping), model_b and given (distinguish), options (order, seed, max_order),
# expect (the keys documented in test_known_answers.py), xfail ({expect key: reason}) for
# engine bugs reported to the lead.

# ---------------------------------------------------------------- Example 2 (Table 1): model A
# a2 = p2 and a3 = -p1 fix the edge normal (H1 is then implied), (a1, a4) are a rotation of
# (p1 p3 + p2 p4, p2 p3 - p1 p4) and fix p3, p4, and a0 then fixes p5: five equations
# a0..a4 (= nu_min = n = 5, the paper's nu of Table 1) give the unique solution p = p_hat.
# The engine's nu counts the graded prefix a0..a4 plus all beta constraints: 6.
- id: ex2-A
  check: identify
  model: library/paper/A.yaml
  expect:
    verdict: globally_identifiable
    solutions: 1
    real_solutions: 1
    dimension: 0
    multiplicity: 1
    parameters: {p1: globally_identifiable, p2: globally_identifiable, p3: globally_identifiable,
                 p4: globally_identifiable, p5: globally_identifiable}
    quantities: {edge_normal: globally_identifiable, vertex_in_gripper: globally_identifiable,
                 edge_offset: globally_identifiable}
    free_parameters: {count: 0}
    symmetries: []
    nu: 6
    nu_prefix: [a0, a1, a2, a3, a4, H1]
    nu_certificate: 5
    certificate: [a0, a1, a2, a3, a4]
    order: 2
    bounds: {n: 5, beta: 1, m: 3, nu_min: 5, k_min: 2, k_max: 2, nu_star_max: 6, nu_max: 11}
    second_point_agrees: true

# Model B: (b2, b3) is (q2, -q1) rotated by theta0, so q1, q2 are unique; b0 + b4 = q5; (b1, b4)
# give U = q1 q4 - q2 q3 + ... and V, linear in (q3, q4) with determinant -(q1^2 + q2^2) = -1.
- id: B
  check: identify
  model: library/paper/B.yaml
  expect:
    verdict: globally_identifiable
    solutions: 1
    dimension: 0
    parameters: {q1: globally_identifiable, q2: globally_identifiable, q3: globally_identifiable,
                 q4: globally_identifiable, q5: globally_identifiable}
    nu_certificate: 5
    order: 2
    bounds: {beta: 1, nu_min: 5, nu_star_max: 6, nu_max: 11}
    second_point_agrees: true

# ---------------------------------------------------------------- Example 3 (Table 1): model C
# Rotating the environment about the face normal leaves F unchanged: a one-dimensional family
# (eq. 21 with a free (p5, p6) on its circle).  K = (a1, a2, a3) (eq. 20) and, with the
# second-order a22 = F_alpha_alpha, p7..p10 are unique.  Krull: a 1-dimensional set in 10
# unknowns needs at least 9 equations, so a 9-equation certificate is minimal.
# nu = 11, not the paper's 10: the first-order rows a4, a5, a6 are K.(w x R v) with w the three
# rotation axes, all perpendicular to K, so they have rank 2 in v = (p7, p8, p9) and order 2 is
# needed (checked independently in test_known_answers.py).
- id: ex3-C
  check: identify
  model: library/paper/C.yaml
  expect:
    verdict: unidentifiable
    solutions: null
    real_solutions: null
    dimension: 1
    parameters: {p1: unidentifiable, p2: unidentifiable, p3: unidentifiable, p4: unidentifiable,
                 p5: unidentifiable, p6: unidentifiable, p7: globally_identifiable,
                 p8: globally_identifiable, p9: globally_identifiable, p10: globally_identifiable}
    quantities: {face_normal: globally_identifiable, vertex_in_gripper: globally_identifiable,
                 face_offset: globally_identifiable}
    free_parameters: {count: 1, among: [p1, p2, p3, p4, p5, p6]}
    symmetries: []
    nu: 11
    nu_certificate: 9
    order: 2
    bounds: {n: 10, beta: 3, m: 6, nu_min: 10, k_min: 2, k_max: 6, nu_star_max: 33, nu_max: 927}
    second_point_agrees: true

# C': two angles.  Two parameter solutions: (p1, p2, p4) -> -(p1, p2, p4) keeps the face normal
# (p1 p4, p2 p4, p3) and hence F; the normal itself (and p3, p7..p10) is unique.
- id: ex3-Cprime
  check: identify
  model: library/paper/Cprime.yaml
  expect:
    verdict: locally_identifiable
    solutions: 2
    real_solutions: 2
    dimension: 0
    parameters: {p1: locally_identifiable, p2: locally_identifiable, p3: globally_identifiable,
                 p4: locally_identifiable, p7: globally_identifiable, p8: globally_identifiable,
                 p9: globally_identifiable, p10: globally_identifiable}
    parameter_values: {p1: 2, p2: 2, p3: 1, p4: 2, p7: 1, p8: 1, p9: 1, p10: 1}
    quantities: {face_normal: globally_identifiable, vertex_in_gripper: globally_identifiable,
                 face_offset: globally_identifiable}
    symmetries: [{p1: -p1, p2: -p2, p4: -p4}]
    nu: 10
    order: 2
    bounds: {n: 8, beta: 2, nu_min: 8, nu_max: 926}
    second_point_agrees: true

# D: the same with the normal (q1 q3, q2 q3, -q4): the flip is (q1, q2, q3) -> -(q1, q2, q3).
- id: D
  check: identify
  model: library/paper/D.yaml
  expect:
    verdict: locally_identifiable
    solutions: 2
    real_solutions: 2
    parameters: {q1: locally_identifiable, q2: locally_identifiable, q3: locally_identifiable,
                 q4: globally_identifiable, q7: globally_identifiable, q8: globally_identifiable,
                 q9: globally_identifiable, q10: globally_identifiable}
    quantities: {face_normal: globally_identifiable, vertex_in_gripper: globally_identifiable,
                 face_offset: globally_identifiable}
    symmetries: [{q1: -q1, q2: -q2, q3: -q3}]
    second_point_agrees: true

# ---------------------------------------------------------------- Example 1 (Table 2): A vs B
# Direction (i), generic p: a5 = 0 = b5 = q1 c - q2 s and a3 = -p1 = b3 = -(q1 c - q2 s) give
# p1 = 0, false at a random p: {a3=b3, a5=b5}; the graded prefix a0..a5 + H_b has 7 equations.
# Uniformly p1 = 0 is allowed; b5 = b6 = 0 is a rotation of (q1, q2) equal to 0, against
# H_b: {a5=b5, a6=b6, H_b1}, prefix a0..a6 + H_b + H_a: nu = 8 as in Table 2.
# Direction (ii): at a random q, a5 = 0 differs from b5(q) at once: {a5=b5}.
- id: ex1-A-B
  check: distinguish
  model: library/paper/A.yaml
  model_b: library/paper/B.yaml
  expect:
    verdict: distinguishable
    uniform_verdict: distinguishable
    order: 2
    nu: 8
    nu_generic: 7
    nu_certificate: 3
    witness: null
    directions: {a_to_b: {generic: contradiction, uniform: contradiction},
                 b_to_a: {generic: contradiction, uniform: contradiction}}
    direction_nu: {a_to_b: {generic: 7, uniform: 8}, b_to_a: {generic: 7, uniform: 8}}
    certificates: {a_to_b: {generic: [a3=b3, a5=b5], uniform: [a5=b5, a6=b6, H_b1]},
                   b_to_a: {generic: [a5=b5], uniform: [a5=b5, a6=b6, H_b1]}}
    bounds: {beta: 1, m: 3, nu_min: 2, k_star: 2, nu_max: 11}
    second_point_agrees: true

# ---------------------------------------------------------------- Example 4 (Table 2): C' vs D
# F_D(phi(p), s) = F_C'(p, s) identically for phi: q1=p1, q2=p2, q3=p4, q4=-p3, q7..q10=p7..p10
# (eq. 27 read the other way): the face normals agree term by term.
- id: ex4-Cprime-D
  check: distinguish
  model: library/paper/Cprime.yaml
  model_b: library/paper/D.yaml
  expect:
    verdict: indistinguishable
    uniform_verdict: indistinguishable
    witness: {q1: p1, q2: p2, q3: p4, q4: -p3, q7: p7, q8: p8, q9: p9, q10: p10}
    direction_witness: {b_to_a: {p1: q1, p2: q2, p3: -q4, p4: q3, p7: q7, p8: q8, p9: q9,
                                 p10: q10}}
    directions: {a_to_b: {generic: witness, uniform: witness},
                 b_to_a: {generic: witness, uniform: witness}}
    nu: null
    nu_certificate: null
    bounds: {beta: 2, nu_min: 3}
    second_point_agrees: true

# With eq. (28), p3 = q3 and p4 = q4: a1 = b1, a2 = b2 give q1 = p1 p4/p3, q2 = p2 p4/p3, so
# H_b1 needs p4^2 = p3^2, false at a random p: {H_b1, given p3=q3, a1=b1, a2=b2}, within the
# prefix a0..a2 + 2 constraints = 5 equations (Table 2's nu for Ex. 4), first order.
# Not uniformly: at p3 = -p4 (p4 = +-1/sqrt 2) q = (-p1, -p2, p3, p4, ...) fits, hence the
# uniform verdict is inconclusive (no contradiction valid for every p).
- id: ex4-Cprime-D-given
  check: distinguish
  model: library/paper/Cprime.yaml
  model_b: library/paper/D.yaml
  given: "p3=q3,p4=q4"
  expect:
    verdict: distinguishable
    uniform_verdict: inconclusive
    order: 1
    nu: null
    nu_generic: 5
    nu_certificate: 4
    # the uniform strength (p and q symbolic: 16 unknowns) is decided modulo primes: exceptional
    # p (cos = -sin) admit a fit, so no contradiction holds for every p (over Q, without
    # Singular, it exceeds UNIFORM_MAX_UNKNOWNS and stays open; the uniform verdict is
    # inconclusive either way)
    directions: {a_to_b: {generic: contradiction, uniform: consistent},
                 b_to_a: {generic: contradiction, uniform: consistent}}
    certificates: {a_to_b: {generic: [H_b1, given p3=q3, a1=b1, a2=b2]},
                   b_to_a: {generic: [H_a1, given p4=q4, a1=b1, a2=b2]}}
    bounds: {beta: 2, m: 6, nu_min: 3, k_star: 1, nu_max: 9}
    second_point_agrees: true
