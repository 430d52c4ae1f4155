# the point uses a symbol that is neither a sensor nor a parameter
name: bad
sensors: [x, y]
parameters: [p]
equations: ["x - p"]
wrenches:
  - force: [0, 0, 1]
    point: [x, y, q]
