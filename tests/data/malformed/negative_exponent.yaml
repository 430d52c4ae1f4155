# a negative exponent makes the model non-polynomial
name: negative-exponent
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*x**-1 - p2*y"
