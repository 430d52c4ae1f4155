# an immediately called lambda
name: lambda
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "(lambda: p1)()*x - p2*y"
