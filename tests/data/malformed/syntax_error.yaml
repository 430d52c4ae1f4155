# dangling operator
name: syntax-error
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*x - p2*y +"
