# the flow sequence is never closed
name: invalid-yaml
sensors: [theta, x, y
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
