# an angle may enter only through sin/cos
name: bare-angle
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*theta + x - p2*y"
