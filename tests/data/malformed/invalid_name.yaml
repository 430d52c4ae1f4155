# 2x is not an identifier
name: invalid-name
sensors: [theta, 2x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) - p2*y"
