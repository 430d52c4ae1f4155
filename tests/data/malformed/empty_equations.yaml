# a contact model needs at least one equation
name: empty-equations
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations: []
