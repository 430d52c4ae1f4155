# 'equations' appears twice: YAML forbids duplicate keys and the first list would be lost
name: duplicate-key
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
equations:
  - "p1*x - p2*y"
