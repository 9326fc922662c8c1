"""The scene's fixed measurements: walls, door openings and their frames, and the camera's far plane."""

from ksaven.world import camera

WALL_HEIGHT = 2.5  # metres, floor to ceiling
WALL_THICKNESS = 0.01  # metres: each room's slab; two back to back make a 2 cm wall
LINTEL_HEIGHT = 2.05  # metres: top of a door opening
FRAME_WIDTH, FRAME_DEPTH = 0.07, 0.015  # metres: the door frame round single doors
FAR = camera.DEPTH_MAX + 2.0  # metres: the far plane lies beyond the depth clip, so clipping is ours
