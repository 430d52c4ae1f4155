# phi is declared an angle but is not a sensor
name: angle-not-sensor
sensors: [theta, x, y]
angles: [phi]
parameters: [p1, p2]
equations:
  - "p1*x - p2*y"
