# The principal-contact catalogue, as data.  `cas-plugin library generate` turns every variant of
# every family into one model file under library/principal_contacts/ (cas_plugin/catalogue.py).
#
# A family is one contact (`contact`: a principal contact or a formation of several) between the
# manipulated object (`obj`, features in the gripper frame) and the environment (`env`, features
# in the world frame).  A side has a pose (`rotation` {z, y, x} composed Rz Ry Rx as in eq. 19;
# planar: {z}; `translation`) and `features` (vertex: point; edge: direction + point, or + offset
# in the plane; face: unit normal + offset).  Each scalar is a slot: u (unknown), k (known to the
# estimator, generic value, listed under `known:` as in eq. 28) or a number (fixed); a fixed angle
# is a multiple of 90 degrees or an exact [cos, sin] pair.
#
# A variant changes the family's sides:
#   known: [path, ...]      every u under the path becomes k (paths: env, obj.rotation, env.rotation.y, ...)
#   set: {path: value}      replaces the value at a dotted path (list entries by index)
#   tag: text               suffix of the model name (only where the codes below do not tell variants apart)
#   note: text              first sentence of the description
#   paper: text             the paper's equation the variant reproduces
#   modalities: [pose, pose+wrench]   what senses the contact (default [pose]): pose+wrench adds
#                           the model <name>-ft, sensed by the gripper pose and a wrist
#                           force-torque sensor (the contact wrenches, multipliers eliminated)
# Names are <dim>d-<contact>-env<code>-obj<code>[-<tag>]; a code is the number of unknown angles
# followed by t when a position or offset is unknown, or k when nothing on that side is unknown.

families:
  - contact: vertex-edge
    title: Vertex of the manipulated polygon on an edge of the environment (planar PC)
    env:
      rotation: {z: u}
      features: [{kind: edge, direction: [1, 0], offset: u}]
    obj:
      features: [{kind: vertex, point: [u, u]}]
    variants:
      - modalities: [pose, pose+wrench]
        note: Environment edge and vertex in the gripper both unknown.
        paper: eq. (12), model A
      - note: Only the environment edge is unknown; the vertex in the gripper is known.
        known: [obj]
      - note: Only the vertex in the gripper is unknown; the environment edge is known.
        known: [env]
      - note: The edge orientation is known (as in eq. 28); its offset and the vertex are unknown.
        known: [env.rotation]
        tag: known-angle

  - contact: edge-vertex
    title: Edge of the manipulated polygon on a vertex of the environment (planar PC)
    env:
      features: [{kind: vertex, point: [u, u]}]
    obj:
      rotation: {z: u}
      features: [{kind: edge, direction: [1, 0], offset: u}]
    variants:
      - modalities: [pose, pose+wrench]
        note: Manipulated edge and environment vertex both unknown.
        paper: eq. (13), model B
      - note: Only the environment vertex is unknown; the edge in the gripper is known.
        known: [obj]
      - note: Only the edge in the gripper is unknown; the environment vertex is known.
        known: [env]
      - note: The edge orientation in the gripper is known; its offset and the vertex are unknown.
        known: [obj.rotation]
        tag: known-angle

  - contact: vertex-face
    title: Vertex of the manipulated polyhedron on a face of the environment (spatial PC)
    env:
      rotation: {z: u, y: u, x: u}
      features: [{kind: face, normal: [0, 0, 1], offset: u}]
    obj:
      features: [{kind: vertex, point: [u, u, u]}]
    variants:
      - modalities: [pose, pose+wrench]
        note: Full environment orientation (three angles); over-parameterized, since every
          rotation about the face normal leaves the contact unchanged (paper Example 3).
        paper: eq. (19), model C
      - note: Environment orientation reduced to two angles (x angle fixed at 0, the C' reduction
          of Example 3).
        set: {env.rotation.x: 0}
        paper: eq. (23), model C'
      - note: Reduced orientation, the vertex on the orthogonal environment face (normal along
          the environment x axis).
        set: {env.rotation.x: 0, env.features.0.normal: [1, 0, 0]}
        tag: normal-x
        paper: eq. (24), model D
      - note: Reduced orientation; only the environment face is unknown, the vertex is known.
        set: {env.rotation.x: 0}
        known: [obj]
      - note: Only the vertex in the gripper is unknown; the environment face is known.
        set: {env.rotation.x: 0}
        known: [env]
      - note: Reduced orientation with the y angle known (eq. 28).
        set: {env.rotation.x: 0}
        known: [env.rotation.y]
        tag: known-ry
        paper: eq. (23) with eq. (28)
      - note: Both poses unknown, the features known - the principal contact of a task in which
          every contact shares the pose of the object in the gripper (two angles and a position)
          and the pose of the environment (three angles and a position), the vertex and the face
          offset being known geometry (library/tasks/peg-in-hole-3d.yaml fixes the environment's
          y and x angles of each face and shares the rest).
        set: {env.translation: [u, u, u], env.features.0.offset: k, obj.rotation: {z: u, y: u},
              obj.translation: [u, u, u], obj.features.0.point: [k, k, k]}

  - contact: face-vertex
    title: Face of the manipulated polyhedron on a vertex of the environment (spatial PC)
    env:
      features: [{kind: vertex, point: [u, u, u]}]
    obj:
      rotation: {z: u, y: u, x: u}
      features: [{kind: face, normal: [0, 0, 1], offset: u}]
    variants:
      - modalities: [pose, pose+wrench]
        note: Full orientation of the manipulated object in the gripper (three angles);
          over-parameterized like model C.
      - note: Object orientation reduced to two angles (x angle fixed at 0).
        set: {obj.rotation.x: 0}
      - note: Reduced orientation; only the environment vertex is unknown, the face is known.
        set: {obj.rotation.x: 0}
        known: [obj]
      - note: Only the face in the gripper is unknown; the environment vertex is known.
        set: {obj.rotation.x: 0}
        known: [env]

  - contact: edge-edge
    title: Edge of the manipulated polyhedron crossing an edge of the environment (spatial PC)
    env:
      rotation: {z: u, y: u}
      features: [{kind: edge, direction: [1, 0, 0], point: [0, u, u]}]
    obj:
      rotation: {z: u, y: u}
      features: [{kind: edge, direction: [1, 0, 0], point: [0, u, u]}]
    # no pose+wrench variant: the line of action through the crossing point makes the
    # eliminated wrench equations longer than a model file may hold (20000 characters per
    # expression, cas_plugin.model.expressions) after 2 minutes of elimination
    variants:
      - note: Only the environment edge is unknown (two angles and its two coordinates across
          the edge); the manipulated edge is known.
        known: [obj]
      - note: Only the manipulated edge in the gripper is unknown; the environment edge is known.
        known: [env]
      - note: The environment edge is unknown; of the manipulated edge only the direction in the
          gripper is known, its position across the edge is unknown.
        known: [obj.rotation]
      - note: The environment edge with a third angle (rotation about the edge, x), redundant
          with its cross coordinates; the manipulated edge is known.
        set: {env.rotation.x: u}
        known: [obj]
      - note: Both edges unknown (12 unknowns), the environment edge in the world and the
          manipulated edge in the gripper; decided modulo primes (over Q it needs more than
          10 minutes).

  - contact: planar-edge-edge
    title: Edge of the manipulated polygon lying on an edge of the environment (planar formation)
    env:
      rotation: {z: u}
      features: [{kind: edge, direction: [1, 0], offset: u}]
    obj:
      rotation: {z: u}
      translation: [u, u]
      features: [{kind: vertex, point: [0, 0]}, {kind: vertex, point: [k, 0]}]
    variants:
      - modalities: [pose, pose+wrench]
        note: Both end vertices of the manipulated edge (at the object origin and at a known
          length along the object x axis) on one environment edge; the object pose in the
          gripper and the environment edge are shared by the two vertex-edge contacts.
      - note: As the shared-pose formation with the object pose in the gripper known; only the
          environment edge is unknown.
        known: [obj]

  - contact: edge-face
    title: Edge of the manipulated polyhedron lying on a face of the environment (spatial formation)
    env:
      rotation: {z: u, y: u}
      features: [{kind: face, normal: [0, 0, 1], offset: u}]
    obj:
      rotation: {z: u, y: u}
      translation: [u, u, u]
      features: [{kind: vertex, point: [0, 0, 0]}, {kind: vertex, point: [k, 0, 0]}]
    variants:
      - modalities: [pose, pose+wrench]
        note: Both end vertices of the manipulated edge (along the object x axis, known length)
          on one environment face; the object pose (two angles, the rotation about the edge is
          irrelevant) and the face are shared by the two vertex-face contacts.
      - note: Edge on a face as above, the face's y angle known (as in eq. 28).
        known: [env.rotation.y]
        tag: known-ry
      - note: Edge on a face, the object orientation in the gripper known and its position
          unknown; the face unknown.
        known: [obj.rotation]
      - note: Edge on a known face; the object pose in the gripper is unknown.
        known: [env]

  - contact: face-edge
    title: Face of the manipulated polyhedron on an edge of the environment (spatial formation)
    env:
      rotation: {z: u, y: u}
      translation: [u, u, u]
      features: [{kind: vertex, point: [0, 0, 0]}, {kind: vertex, point: [k, 0, 0]}]
    obj:
      rotation: {z: u, y: u}
      features: [{kind: face, normal: [0, 0, 1], offset: u}]
    variants:
      - modalities: [pose, pose+wrench]
        note: Both end vertices of an environment edge (along the environment x axis, known
          length) on one face of the manipulated object; the environment pose and the face are
          shared by the two face-vertex contacts.

  - contact: face-face
    title: Face of the manipulated polyhedron on a face of the environment (spatial formation)
    env:
      rotation: {z: u, y: u}
      features: [{kind: face, normal: [0, 0, 1], offset: u}]
    obj:
      rotation: {z: u, y: u, x: u}
      translation: [u, u, u]
      features:
        - {kind: vertex, point: [0, 0, 0]}
        - {kind: vertex, point: [k, 0, 0]}
        - {kind: vertex, point: [0, k, 0]}
    variants:
      - modalities: [pose, pose+wrench]
        note: Three vertices of a manipulated face (known positions in the object frame) on a
          known environment face; the object pose in the gripper (three angles and the origin)
          is unknown and shared by the three vertex-face contacts.
        known: [env]
      - note: Three vertices of a manipulated face on an unknown environment face; the object
          orientation in the gripper is known and its origin unknown.
        known: [obj.rotation]
      - note: Three vertices of a manipulated face on an unknown environment face, the object
          pose in the gripper unknown too (14 unknowns; decided modulo primes, 96 s over Q).
