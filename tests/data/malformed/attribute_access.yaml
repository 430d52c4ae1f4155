# attribute access
name: attribute-access
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1.real*x - p2*y"
