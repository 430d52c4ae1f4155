# p9 is declared known but is not a parameter
name: known-not-declared
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
known: [p9]
equations:
  - "p1*cos(theta) + x - p2*y"
