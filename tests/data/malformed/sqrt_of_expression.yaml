# sqrt takes only a rational square
name: sqrt-of-expression
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "sqrt(x)*p1 - p2*y"
