# cos of an expression, not of a declared angle
name: trig-of-expression
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(2*theta) + x - p2*y"
