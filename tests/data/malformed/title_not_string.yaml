# title must be a string
name: title-not-string
title: 42
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
