# exponents are capped at 64
name: exponent-too-large
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*x**65 - p2*y"
