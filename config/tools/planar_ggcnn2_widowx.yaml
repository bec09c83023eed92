# GG-CNN2 for the WidowX (train_planar --config config/tools/planar_ggcnn2_widowx.yaml --data DIR
# of planar_widowx.yaml): planar_ggcnn2.yaml with the opening scale of the WidowX, whose pads open
# 56 mm (50 stored px at 1.1 mm per px); every other key as there (docs/planar.md "Networks").
network:
  architecture: ggcnn2    # ggcnn2 | grconvnet | unet
  bins: 3                 # N angle bins: 4N output channels (Q, cos 2θ, sin 2θ, W per bin)
  input_size: 160         # side the network sees: the 320² depth and its labels are resized
                          # to it (0 = the stored size); 160 makes a CPU epoch 4x cheaper
  width: 16               # filters 16, 16, 32, 16 (66.8 k parameters with 3 bins)
maps:                     # ground truth, planar/grasp_maps.h
  map: binary             # binary | soft | strong
  # sigma: 0.5            # soft / strong Gaussian (default 2 soft, 0.5 strong)
  max_width_px: 64        # opening (stored-image px) that maps to W = 1 (Panda's: 150)
training:
  # loss: mse             # mse | smooth_l1; default: mse (GG-CNN2, UNet), smooth_l1 (GR-ConvNet)
  positional_loss: true   # cos, sin and W terms weighted per pixel by the true Q
  epochs: 60
  batch_size: 8
  lr: 0.002               # Adam (the published 0.001 learns too slowly for a CPU budget)
  images_per_epoch: 200   # a random subset of the train images per epoch (0 = all)
  val_images: 80          # first N validation images (0 = all)
  val_split: val
  patience: 8             # early stop after this many epochs without a better val IoU-Avg
  max_minutes: 0          # stop after the epoch that passes this wall time (0 = none)
  threads: 1              # torch threads
  seed: 1
  augment: true           # random flips and quarter turns of image and labels
prediction:               # post-processing (NetworkPredictor)
  smooth_sigma: 2.0       # Gaussian σ on each bin's Q (network px) before the peaks; 0 = none
  num_grasps: 5           # peaks returned, best first
  min_distance_px: 8      # peaks at least this far apart (network px)
  # min_quality: 0.1      # peaks with a Q at or below this are dropped (default: none)
  jaw_fraction: 0.5       # predicted jaw = half the opening (the metric's test-time rule)
  precision: f32          # f32 | bf16: arithmetic of the oneDNN forward (bf16 moves the
                          # metrics a little, docs/planar.md "Speed")
  reference_forward: false  # true: the libtorch forward (the reference; 1.2-16x slower)
