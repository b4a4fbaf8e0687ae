# A user-defined hand: a two-finger gripper whose fingers have a trapezoid
# cross-section (wide at the base, narrow at the contact pad), seen along the
# approach axis. All lengths in millimetres, angles in degrees.
#
# Each finger has its own frame: x points outwards along `direction_deg` (the
# way the finger moves as the hand opens), the origin is the middle of the
# contact face, and x = 0 is the contact face itself. Polygons must lie at
# x >= 0 (outside the gap). At opening d the finger frame's origin sits d/2
# from the hand centre. The contact region is the convex hull of the contact
# edges (x = 0, |y| <= contact_breadth_mm / 2) of all fingers.
type: polygon
opening_min_mm: 20        # smallest distance between opposite contact faces
opening_max_mm: 60        # largest distance between opposite contact faces
insertion_depth_mm: 30    # w: how far the fingertips go below the grasp level h
symmetry_deg: 180         # smallest rotation mapping the hand onto itself (default 360 = none)
fingers:
  - direction_deg: 0          # finger 0 moves towards +x
    contact_breadth_mm: 16    # length of the contact edge on x = 0
    polygon_mm: [[0, -8], [6, -12], [14, -12], [14, 12], [6, 12], [0, 8]]
  - direction_deg: 180        # finger 1 moves towards -x, same shape
    contact_breadth_mm: 16
    polygon_mm: [[0, -8], [6, -12], [14, -12], [14, 12], [6, 12], [0, 8]]
