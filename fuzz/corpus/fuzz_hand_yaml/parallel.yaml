# Parallel two-finger hand like the one of Mano et al. (ICRA 2019) / Domae et al.
# (ICRA 2014). Equal to graspability::defaultParallelHand().
#
# All lengths in millimetres. The hand is seen along its approach axis: the two
# fingers close along x, finger breadth runs along y. The hand is 180° symmetric.
type: parallel            # parallel | three_finger | polygon
finger_width_mm: 10       # thickness of each finger along the closing axis
finger_breadth_mm: 20     # width of each finger across the closing axis (= contact breadth)
opening_min_mm: 20        # smallest distance between the two contact faces
opening_max_mm: 60        # largest distance between the two contact faces
insertion_depth_mm: 30    # w: how far the fingertips go below the grasp level h
