# at least one sensor is needed
name: empty-sensors
sensors: []
parameters: [p1]
equations:
  - "p1 - 1"
