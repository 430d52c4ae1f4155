# a string literal inside an expression
name: string-constant
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "'abc'*p1*x - p2*y"
