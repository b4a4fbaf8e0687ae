# Three-finger hand: fingers 120° apart, moving radially on a circle; the
# opening is the diameter of the circle on which the contact faces lie.
# The hand is 120° symmetric. All lengths in millimetres.
type: three_finger        # parallel | three_finger | polygon
finger_width_mm: 10       # radial thickness of each finger
finger_breadth_mm: 15     # tangential width of each finger (= contact breadth)
opening_min_mm: 20        # smallest diameter of the contact circle
opening_max_mm: 60        # largest diameter of the contact circle
insertion_depth_mm: 30    # w: how far the fingertips go below the grasp level h
