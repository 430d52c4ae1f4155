# dividing by a parameter makes the model non-polynomial
name: division-by-symbol
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "x/p1 - p2*y"
