name: finite-constraint
title: A parameter with a finite constraint set
sensors: [x]
parameters: [p1, p2]
equations: ["p2*x - p1"]
constraints: ["p2**2 - 1"]
