# the second equation involves no sensor: it belongs under constraints
name: equation-without-sensor
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
  - "p1 - 2*p2"
