# sensors must be a YAML list, not a comma-separated string
name: sensors-not-list
sensors: "theta, x, y"
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
