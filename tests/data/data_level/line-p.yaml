name: line-p
sensors: [x, y]
parameters: [p1, p2]
equations: ["x + p1*y + p2"]
