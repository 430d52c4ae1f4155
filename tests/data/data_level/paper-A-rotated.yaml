name: paper-A-rotated
sensors:
- theta
- x
- y
angles:
- theta
parameters:
- q1
- q2
- q3
- q4
- q5
equations:
- q5 + ((4/5*q1 + 3/5*q2)*q3 - (3/5*q1 - 4/5*q2)*q4)*cos(theta) - ((3/5*q1 - 4/5*q2)*q3 + (4/5*q1 + 3/5*q2)*q4)*sin(theta) + (4/5*q1 + 3/5*q2)*x - (3/5*q1 - 4/5*q2)*y
constraints:
- q1**2 + q2**2 - 1
title: Paper model A with its normal rotated by the fixed angle (3/5, 4/5)
