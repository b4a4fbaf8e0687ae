# The hand of the upstream FGE's wire-bin demo (fast-graspability-baseline:
# depth.png / result.png), its pixel parameters translated to millimetres
# (1 mm pixels): 16 mm fingers, 40 mm breadth, a fixed 80 mm opening, 7.5 mm
# insertion. Used with --heightmap --pixel-mm 1 --height-step-mm 0.3
# --zero-is-unknown --angle-step-deg 45 --level-step-mm 6 --max-levels 11.
type: parallel
finger_width_mm: 16
finger_breadth_mm: 40
opening_min_mm: 80
opening_max_mm: 80
insertion_depth_mm: 7.5
