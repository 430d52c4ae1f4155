# YAML tags that construct Python objects must be refused (safe loader): nothing runs
name: !!python/object/apply:os.system ["touch /tmp/cas_plugin_malformed_pwned"]
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*cos(theta) + x - p2*y"
