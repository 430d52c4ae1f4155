# x is both a sensor and a parameter
name: parameter-is-sensor
sensors: [theta, x, y]
angles: [theta]
parameters: [x, p1]
equations:
  - "p1*cos(theta) + x - y"
