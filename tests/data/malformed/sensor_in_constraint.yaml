# constraints H(p) may use parameters only
name: sensor-in-constraint
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
constraints:
  - "p1**2 + x**2 - 1"
