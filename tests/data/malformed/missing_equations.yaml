# the required field 'equations' is absent
name: missing-equations
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
