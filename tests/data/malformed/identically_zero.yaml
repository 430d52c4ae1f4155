# x - x is identically zero
name: identically-zero
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
  - "x - x"
