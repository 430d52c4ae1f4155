# a quantity is a function of the parameters only
name: quantity-with-sensor
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
quantities:
  offset: ["p1*x"]
