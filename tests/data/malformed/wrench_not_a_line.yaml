# a line of action is a mapping {force, point[, direction]}
name: bad
sensors: [x, y]
parameters: [p]
equations: ["x - p"]
wrenches:
  - [1, 0, "x"]
