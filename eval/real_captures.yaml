# Real captures of ../shared/data with ground truth, for `graspability eval`
# (docs/eval.md). Paths are relative to data_root, which is relative to this
# file: the repository's sibling folder shared/data. `--data-root DIR`
# replaces it. The ground truth is never an input of the detection.
data_root: ../../shared/data
# Extra detect flags for every capture (none: the detect defaults).
detect: {}
captures:
  # PhoXi S, top-down into bins of household items; gqcnn segmasks.
  - name: phoxi-dexnet-0
    family: phoxi-bin
    input: gqcnn/examples/clutter/phoxi/dex-net_4.0/depth_0.npy
    intrinsics: gqcnn/calib/phoxi.intr
    truth: {mask: gqcnn/examples/clutter/phoxi/dex-net_4.0/segmask_0.png}
  - name: phoxi-dexnet-1
    family: phoxi-bin
    input: gqcnn/examples/clutter/phoxi/dex-net_4.0/depth_1.npy
    intrinsics: gqcnn/calib/phoxi.intr
    truth: {mask: gqcnn/examples/clutter/phoxi/dex-net_4.0/segmask_1.png}
  - name: phoxi-fcgqcnn-0
    family: phoxi-bin
    input: gqcnn/examples/clutter/phoxi/fcgqcnn/depth_0.npy
    intrinsics: gqcnn/calib/phoxi.intr
    truth: {mask: gqcnn/examples/clutter/phoxi/fcgqcnn/segmask_0.png}
  - name: phoxi-fcgqcnn-1
    family: phoxi-bin
    input: gqcnn/examples/clutter/phoxi/fcgqcnn/depth_1.npy
    intrinsics: gqcnn/calib/phoxi.intr
    truth: {mask: gqcnn/examples/clutter/phoxi/fcgqcnn/segmask_1.png}
  # Primesense Carmine over a foam board, the robot's fingers in view; gqcnn segmasks.
  - name: primesense-clutter-0
    family: primesense-board
    input: gqcnn/examples/clutter/primesense/depth_0.npy
    intrinsics: gqcnn/calib/primesense.intr
    truth: {mask: gqcnn/examples/clutter/primesense/segmask_0.png}
  - name: primesense-clutter-1
    family: primesense-board
    input: gqcnn/examples/clutter/primesense/depth_1.npy
    intrinsics: gqcnn/calib/primesense.intr
    truth: {mask: gqcnn/examples/clutter/primesense/segmask_1.png}
  - name: primesense-clutter-3
    family: primesense-board
    input: gqcnn/examples/clutter/primesense/depth_3.npy
    intrinsics: gqcnn/calib/primesense.intr
    truth: {mask: gqcnn/examples/clutter/primesense/segmask_3.png}
  - name: primesense-single-0
    family: primesense-board
    input: gqcnn/examples/single_object/primesense/depth_0.npy
    intrinsics: gqcnn/calib/primesense.intr
    truth: {mask: gqcnn/examples/single_object/primesense/segmask_0.png}
  - name: primesense-single-1
    family: primesense-board
    input: gqcnn/examples/single_object/primesense/depth_1.npy
    intrinsics: gqcnn/calib/primesense.intr
    truth: {mask: gqcnn/examples/single_object/primesense/segmask_1.png}
  - name: primesense-single-2
    family: primesense-board
    input: gqcnn/examples/single_object/primesense/depth_2.npy
    intrinsics: gqcnn/calib/primesense.intr
    truth: {mask: gqcnn/examples/single_object/primesense/segmask_2.png}
  - name: primesense-single-3
    family: primesense-board
    input: gqcnn/examples/single_object/primesense/depth_3.npy
    intrinsics: gqcnn/calib/primesense.intr
    truth: {mask: gqcnn/examples/single_object/primesense/segmask_3.png}
  # RealSense SR300, oblique view into a red tote; truth: the empty tote's capture.
  - name: arc-tote-0
    family: arc-tote
    input: arc-robot-vision/parallel-jaw-grasping/convnet/demo/input-0.depth.png
    intrinsics: arc-robot-vision/parallel-jaw-grasping/convnet/demo/camera-0.intrinsics.txt
    depth_scale: 0.0001
    truth: {empty_scene: arc-robot-vision/parallel-jaw-grasping/convnet/demo/background-0.depth.png, min_difference_mm: 8}
  # mOSD: Kinect clouds of tabletop objects; per-point labels, >= 20 are objects.
  - name: mosd-learn20
    family: mosd-tabletop
    input: pcl-data-mosd/learn20.pcd
    truth: {label_field: label, min_label: 20}
  - name: mosd-learn30
    family: mosd-tabletop
    input: pcl-data-mosd/learn30.pcd
    truth: {label_field: label, min_label: 20}
  - name: mosd-test8
    family: mosd-tabletop
    input: pcl-data-mosd/test8.pcd
    truth: {label_field: label, min_label: 20}
  - name: mosd-test36
    family: mosd-tabletop
    input: pcl-data-mosd/test36.pcd
    truth: {label_field: label, min_label: 20}
  - name: mosd-test45
    family: mosd-tabletop
    input: pcl-data-mosd/test45.pcd
    truth: {label_field: label, min_label: 20}
  - name: mosd-test57
    family: mosd-tabletop
    input: pcl-data-mosd/test57.pcd
    truth: {label_field: label, min_label: 20}
