# Known parameters mean known to the estimator (docs/task-files.rst), hand-derived answers.
# A vertex of the gripped polygon (grasp gx, gy shared) slides on wall w1 or on wall w2
# (paper model A; the normal of wall w is (w_s, -w_c), its offset private).  A motion on w1
# moves the vertex along w1 and turns it freely; the w2 hypothesis needs a gripper point
# q whose distance along w2's normal stays constant: with w2's normal free it turns to
# w1's (indistinguishable); with both normals known and different it cannot, since the
# point would move along w1 (distinguishable).  Making only w1 known leaves w2 free.
task:
  name: known-walls
  dimension: 2
  states:
    - name: on-w1
      contacts: [{model: paper-A, shared: {p1: w1_c, p2: w1_s, p3: gx, p4: gy}}]
    - name: on-w2
      contacts: [{model: paper-A, shared: {p1: w2_c, p2: w2_s, p3: gx, p4: gy}}]
cases:
  - known: []
    verdict: indistinguishable
    reason: the two states have the same model
  - known: [w1_c, w1_s, w2_c, w2_s]
    verdict: distinguishable
  - known: [w1_c, w1_s]
    verdict: indistinguishable
  - known: [w2_c, w2_s]
    verdict: indistinguishable
