# exponents must be integer literals
name: float-exponent
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1**2.0*x - p2*y"
