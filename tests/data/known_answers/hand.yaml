# Hand-derived known answers, one or more of each verdict kind (planar and spatial).
# Read by tests/test_known_answers.py; the derivation of each answer is in its comment.

# ---------------------------------------------------------------- locally identifiable
# Fingertip on a circular fixture of unknown radius r centred at the origin:
# F = x^2 + y^2 - r^2.  Only a0 = x0^2 + y0^2 - r^2 involves r (a1 = 2 x0, a2 = 2 y0, a3 = a5 = 2,
# a4 = 0), so r^2 = r_hat^2: exactly two solutions r = +-r_hat, both real; F(-r) = F(r) is a
# symmetry.  One equation (a0) at order 0 suffices.
- id: circle-radius
  check: identify
  model:
    name: circle-radius
    sensors: [x, y]
    parameters: [r]
    equations: ["x**2 + y**2 - r**2"]
  expect:
    verdict: locally_identifiable
    solutions: 2
    real_solutions: 2
    multiplicity: 2
    dimension: 0
    parameters: {r: locally_identifiable}
    parameter_values: {r: 2}
    symmetries: [{r: -r}]
    nu: 1
    certificate: [a0]
    order: 0
    second_point_agrees: true

# Slope p1^3 + p1: a0 and a1 give t^3 + t = c_hat.  t -> t^3 + t is strictly increasing
# (derivative 3 t^2 + 1 > 0), so one real root; the discriminant -4 - 27 c_hat^2 < 0 gives two
# complex conjugate ones: 3 complex solutions, 1 real, locally identifiable.
- id: cubic-slope
  check: identify
  model:
    name: cubic-slope
    sensors: [x, y]
    parameters: [p1]
    equations: ["(p1**3 + p1)*x - y"]
  expect:
    verdict: locally_identifiable
    solutions: 3
    real_solutions: 1
    dimension: 0
    symmetries: []
    nu: 1
    order: 0
    second_point_agrees: true

# ---------------------------------------------------------------- unidentifiable
# Only the combination p1 + p2 appears: a1 = p1 + p2, a0 then fixes p3.  The solution set
# {p1 + p2 = s_hat, p3 = p3_hat} is a line: dimension 1, p3 and the quantity p1 + p2 unique,
# p1 and p2 each free.  Two equations (a0, a1) = n - dim, so the certificate is minimal.
- id: sum-only
  check: identify
  model:
    name: sum-only
    sensors: [x, y]
    parameters: [p1, p2, p3]
    equations: ["(p1 + p2)*x + p3 - y"]
    quantities: {slope: ["p1 + p2"]}
  expect:
    verdict: unidentifiable
    solutions: null
    dimension: 1
    parameters: {p1: unidentifiable, p2: unidentifiable, p3: globally_identifiable}
    quantities: {slope: globally_identifiable}
    free_parameters: {count: 1, among: [p1, p2]}
    nu: 2
    certificate: [a0, a1]
    order: 1
    second_point_agrees: true

# The same model with p2 known (eq. 28 style): p1 = s_hat - p2 is now unique.
- id: sum-only-p2-known
  check: identify
  model:
    name: sum-only-p2-known
    sensors: [x, y]
    parameters: [p1, p2, p3]
    known: [p2]
    equations: ["(p1 + p2)*x + p3 - y"]
  expect:
    verdict: globally_identifiable
    solutions: 1
    dimension: 0
    parameters: {p1: globally_identifiable, p3: globally_identifiable}
    certificate: [a0, a1]
    second_point_agrees: true

# Spatial: a vertex at height p4 below the gripper on a floor at height p1, gripper rotating
# about z only: F = z + p4 - p1.  Only p1 - p4 is seen: a line of solutions, the height
# difference unique.  a0 alone (order 0).
- id: spatial-floor-height
  check: identify
  model:
    name: spatial-floor-height
    sensors: [x, y, z, alpha]
    angles: [alpha]
    parameters: [p1, p4]
    equations: ["z + p4 - p1"]
    quantities: {height: ["p1 - p4"]}
  expect:
    verdict: unidentifiable
    dimension: 1
    parameters: {p1: unidentifiable, p4: unidentifiable}
    quantities: {height: globally_identifiable}
    free_parameters: {count: 1, among: [p1, p4]}
    nu: 1
    order: 0
    second_point_agrees: true

# ---------------------------------------------------------------- globally identifiable
# Spatial: a vertex (p2, p3) in the gripper on the wall x = p1, gripper rotating about z:
# F = x + p2 cos(alpha) - p3 sin(alpha) - p1.  a4 = F_alpha = -p2 s - p3 c and
# a14 = F_alpha_alpha = -p2 c + p3 s are a rotation of (p2, p3): unique; a0 then gives p1.
# Sensors [x, y, z, alpha]: a4 is the 4th first-order coefficient, a14 the last second-order.
- id: spatial-wall
  check: identify
  model:
    name: spatial-wall
    sensors: [x, y, z, alpha]
    angles: [alpha]
    parameters: [p1, p2, p3]
    equations: ["x + p2*cos(alpha) - p3*sin(alpha) - p1"]
  expect:
    verdict: globally_identifiable
    solutions: 1
    dimension: 0
    parameters: {p1: globally_identifiable, p2: globally_identifiable, p3: globally_identifiable}
    nu: 3
    nu_prefix: [a0, a4, a14]
    certificate: [a0, a4, a14]
    order: 2
    bounds: {n: 3, beta: 0, m: 4, nu_min: 3, k_max: 2}
    second_point_agrees: true

# Planar multiple contact: two vertices (p3, p4), (p6, p7) of the gripped polygon on the same
# edge (normal (p2, -p1), offset p5).  a2.1 = p2, a3.1 = -p1; (a0.i, a1.i) give the rotated
# vertex i up to the shared p5, and a4.1 = F1_theta_theta gives p5 = a0.1 + a4.1 - p2 x + p1 y:
# 7 equations for 7 unknowns (H1 implied), unique solution.  Prefix a0.1 ... a4.1 + H1 = 8.
- id: two-vertices-one-edge
  check: identify
  model:
    name: two-vertices-one-edge
    sensors: [theta, x, y]
    angles: [theta]
    parameters: [p1, p2, p3, p4, p5, p6, p7]
    equations:
      - "p5 + (p2*p3 - p1*p4)*cos(theta) - (p1*p3 + p2*p4)*sin(theta) + p2*x - p1*y"
      - "p5 + (p2*p6 - p1*p7)*cos(theta) - (p1*p6 + p2*p7)*sin(theta) + p2*x - p1*y"
    constraints: ["p1**2 + p2**2 - 1"]
  expect:
    verdict: globally_identifiable
    solutions: 1
    dimension: 0
    parameters: {p1: globally_identifiable, p2: globally_identifiable, p3: globally_identifiable,
                 p4: globally_identifiable, p5: globally_identifiable, p6: globally_identifiable,
                 p7: globally_identifiable}
    nu: 8
    nu_prefix: [a0.1, a0.2, a1.1, a1.2, a2.1, a3.1, a4.1, H1]
    nu_certificate: 7
    order: 2
    second_point_agrees: true

# ---------------------------------------------------------------- indistinguishable
# The same line written with q = -p: F_B(-p1, -p2) = p1 x + p2 - y = F_A(p1, p2) identically.
- id: line-sign-reparameterized
  check: distinguish
  model:
    name: line-a
    sensors: [x, y]
    parameters: [p1, p2]
    equations: ["p1*x + p2 - y"]
  model_b:
    name: line-b
    sensors: [x, y]
    parameters: [q1, q2]
    equations: ["-q1*x - q2 - y"]
  expect:
    verdict: indistinguishable
    uniform_verdict: indistinguishable
    witness: {q1: -p1, q2: -p2}
    direction_witness: {b_to_a: {p1: -q1, p2: -q2}}
    directions: {a_to_b: {generic: witness}, b_to_a: {generic: witness}}
    nu: null
    second_point_agrees: true

# Planar, with an angle: a probe (p1, p2) in the gripper on the wall x = p3, written once with
# the probe's second coordinate and the wall offset negated: q1 = p1, q2 = -p2, q3 = -p3 maps
# q1 cos - q2 sin + x + q3 onto p1 cos + p2 sin + x - p3.
- id: probe-reparameterized
  check: distinguish
  model:
    name: probe-a
    sensors: [theta, x]
    angles: [theta]
    parameters: [p1, p2, p3]
    equations: ["p1*cos(theta) + p2*sin(theta) + x - p3"]
  model_b:
    name: probe-b
    sensors: [theta, x]
    angles: [theta]
    parameters: [q1, q2, q3]
    equations: ["q1*cos(theta) - q2*sin(theta) + x + q3"]
  expect:
    verdict: indistinguishable
    uniform_verdict: indistinguishable
    witness: {q1: p1, q2: -p2, q3: -p3}
    direction_witness: {b_to_a: {p1: q1, p2: -q2, p3: -q3}}
    second_point_agrees: true

# ---------------------------------------------------------------- distinguishable
# Planar: a point probe on the wall x = p1 or on the floor y = q1.  a1 = F_x is 1 for A and 0
# for B whatever the parameters: {a1=b1} in both directions at both strengths; the prefix is
# a0, a1 (beta = 0): nu = 2, first order.
- id: wall-vs-floor-planar
  check: distinguish
  model:
    name: wall
    sensors: [x, y]
    parameters: [p1]
    equations: ["x - p1"]
  model_b:
    name: floor
    sensors: [x, y]
    parameters: [q1]
    equations: ["y - q1"]
  expect:
    verdict: distinguishable
    uniform_verdict: distinguishable
    order: 1
    nu: 2
    nu_generic: 2
    nu_certificate: 1
    certificates: {a_to_b: {generic: [a1=b1], uniform: [a1=b1]},
                   b_to_a: {generic: [a1=b1], uniform: [a1=b1]}}
    bounds: {beta: 0, m: 2, nu_min: 1, k_star: 1, nu_max: 3}
    second_point_agrees: true

# Spatial: the rotating vertex of spatial-wall against a tool tip on the floor z = q1.  Again
# a1 = F_x is 1 against 0: {a1=b1}, first order, nu = 2.
- id: wall-vs-floor-spatial
  check: distinguish
  model:
    name: spatial-wall
    sensors: [x, y, z, alpha]
    angles: [alpha]
    parameters: [p1, p2, p3]
    equations: ["x + p2*cos(alpha) - p3*sin(alpha) - p1"]
  model_b:
    name: spatial-floor
    sensors: [x, y, z, alpha]
    angles: [alpha]
    parameters: [q1]
    equations: ["z - q1"]
  expect:
    verdict: distinguishable
    uniform_verdict: distinguishable
    order: 1
    nu: 2
    nu_certificate: 1
    certificates: {a_to_b: {generic: [a1=b1]}, b_to_a: {generic: [a1=b1]}}
    bounds: {beta: 0, m: 4, k_star: 1, nu_max: 5}
    second_point_agrees: true

# Planar: a point probe on the wall x = p1 (one contact) against the same probe in the corner of
# that wall and the floor y = q2 (a double contact).  A's data leave y free, so no q makes
# y - q2 vanish: direction (i) is contradictory (F_y of B's second equation is 1, A has nothing
# to match it: 0 = 1); direction (ii) likewise (a2 = 0 against b2.2 = 1).  Distinguishable.
- id: single-vs-double-contact
  check: distinguish
  model:
    name: wall-only
    sensors: [x, y]
    parameters: [p1]
    equations: ["x - p1"]
  model_b:
    name: wall-and-floor
    sensors: [x, y]
    parameters: [q1, q2]
    equations: ["x - q1", "y - q2"]
  expect:
    verdict: distinguishable
    directions: {a_to_b: {generic: contradiction}, b_to_a: {generic: contradiction}}
    witness: null
    certificates: {b_to_a: {generic: [0=b2.2]}}
