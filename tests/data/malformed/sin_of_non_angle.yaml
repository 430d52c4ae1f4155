# x is a position, not an angle
name: sin-of-non-angle
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*sin(x) + y - p2"
