# A wider parallel two-finger hand for household objects (cans, boxes) on a
# table: 15 mm fingers, 25 mm breadth, 30–120 mm opening, 40 mm insertion.
# All lengths in millimetres; see hands/parallel.yaml for the meaning of the keys.
type: parallel
finger_width_mm: 15
finger_breadth_mm: 25
opening_min_mm: 30
opening_max_mm: 120
insertion_depth_mm: 40
