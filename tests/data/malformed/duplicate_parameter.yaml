# p1 is declared twice
name: duplicate-parameter
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2, p1]
equations:
  - "p1*cos(theta) + x - p2*y"
