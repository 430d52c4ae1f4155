name: two-vertices-edge
title: Two vertices (u, w) and (u+1, w) of the held polygon on one edge
sensors: [theta, x, y]
angles: [theta]
parameters: [n1, n2, d, u, w]
equations:
  - "n1*(x + cos(theta)*u - sin(theta)*w) + n2*(y + sin(theta)*u + cos(theta)*w) - d"
  - "n1*(x + cos(theta)*(u + 1) - sin(theta)*w) + n2*(y + sin(theta)*(u + 1) + cos(theta)*w) - d"
constraints:
  - "n1**2 + n2**2 - 1"
quantities:
  edge_normal: [n1, n2]
  edge_offset: [d]
  vertex: [u, w]
