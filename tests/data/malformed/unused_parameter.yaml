# p3 appears in no equation and no constraint
name: unused-parameter
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2, p3]
equations:
  - "p1*cos(theta) + x - p2*y"
