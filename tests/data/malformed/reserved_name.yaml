# pi is reserved
name: reserved-name
sensors: [theta, x, y]
angles: [theta]
parameters: [pi, p2]
equations:
  - "pi*cos(theta) + x - p2*y"
