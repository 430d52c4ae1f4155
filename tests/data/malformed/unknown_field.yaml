# 'constraint' is a typo for 'constraints'
name: unknown-field
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
constraint:
  - "p1**2 + p2**2 - 1"
