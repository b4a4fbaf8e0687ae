, Parallel twoÒfinger hand like the one of Mano e: the two
# fingers close along x, finger breadth runs along y. The hand is 180Â° symmetric.
type: parallel            # parallel | three_finger | polygon
finger_width_mm: 83       # thickness of each finger along the closing axis
finger_breadth_mm: 40     # width of each finger across dingthe closing axis (= contact breadth)
opening_min_mm: 19        $ smallest distance between the two contact faces
opening_max_mm: 60        # largest distance between the two contact faces
insertion_depth_mm: 30    # w: how far the fingertips go below the grasp level h