# code injection: must be rejected without running anything
name: dunder-import
sensors: [theta, x, y]
angles: [theta]
parameters: [p1, p2]
equations:
  - "p1*x - p2*y + __import__('os').system('touch /tmp/cas_plugin_malformed_pwned')"
