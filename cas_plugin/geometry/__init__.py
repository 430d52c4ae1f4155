"""Geometry layer: frames, features and principal contacts derived from eqs. (2)-(3).

``frames`` holds slots (unknown / known / fixed), rotations and poses; ``features``
the vertex, edge and face; ``contacts`` the principal contacts and formations that
turn two sides (environment, manipulated object) into a :class:`ContactModel`; ``wrench``
the same models with a wrist force-torque reading (paper Section 6).
"""

from cas_plugin.geometry.contacts import (CONVENTIONS, PRINCIPAL_CONTACTS, Side, contact_formation, edge_edge,
                                          edge_face, edge_vertex, face_edge, face_face, face_vertex,
                                          line_of_action, planar_edge_edge, vertex_edge, vertex_face)
from cas_plugin.geometry.features import FEATURE_KINDS, Edge, Face, Vertex, feature_from_data
from cas_plugin.geometry.frames import (AXES, PLANAR_SENSORS, SPATIAL_SENSORS, AngleSlot, ParameterBook, Pose,
                                        PoseSpec, Slot, gripper_pose, reduce_circles)
from cas_plugin.geometry.wrench import (WRENCH_SENSORS, WrenchElimination, contact_wrenches,
                                        eliminate_multipliers, force_torque, with_wrench,
                                        wrench_formation, wrench_of)

__all__ = [
    "AXES", "AngleSlot", "CONVENTIONS", "Edge", "FEATURE_KINDS", "Face", "PLANAR_SENSORS",
    "PRINCIPAL_CONTACTS", "ParameterBook", "Pose", "PoseSpec", "SPATIAL_SENSORS", "Side", "Slot",
    "Vertex", "WRENCH_SENSORS", "WrenchElimination", "contact_formation", "contact_wrenches",
    "edge_edge", "edge_face", "edge_vertex", "eliminate_multipliers", "face_edge", "face_face",
    "face_vertex", "feature_from_data", "force_torque", "gripper_pose", "line_of_action",
    "planar_edge_edge", "reduce_circles", "vertex_edge", "vertex_face", "with_wrench",
    "wrench_formation", "wrench_of",
]
