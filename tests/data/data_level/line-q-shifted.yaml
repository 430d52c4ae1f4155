name: line-q-shifted
sensors: [x, y]
parameters: [q1, q2]
equations: ["x + q1*y + q2 + 3"]
