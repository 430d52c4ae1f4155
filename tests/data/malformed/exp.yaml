# exp is outside the whitelist
name: exp
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*exp(theta) + x - p2*y"
