name: paper-A-negated
sensors:
- theta
- x
- y
angles:
- theta
parameters:
- p1
- p2
- p3
- p4
- p5
equations:
- -(p5 + (p2*p3 - p1*p4)*cos(theta) - (p1*p3 + p2*p4)*sin(theta) + p2*x - p1*y)
constraints:
- p1**2 + p2**2 - 1
title: Paper model A written as -F
