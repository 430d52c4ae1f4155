# a spatial force has 3 components, not 4
name: bad
sensors: [x, y]
parameters: [p]
equations: ["x - p"]
wrenches:
  - force: [0, 0, 1, 0]
    point: [x, y, 0]
