# spaces and ! are not allowed in a model name
name: "my model!"
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
