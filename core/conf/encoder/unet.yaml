# Semantic U-Net (ResNet18 encoder) on RGB, 27 classes; half width by default
# (3.4 M parameters: docs/design.md, "Frozen encoders").
name: unet
width: 32                  # 64 = reference ResNet18 widths (512x7x7 bottleneck)
dec_out: 64                # last decoder layer channels (WS-MGMap projects this; keep 64)
blocks: [2, 2, 2, 2]
frames_per_house: 60       # per house: 6 dataset train houses + 60 extra = 3,960 frames (r2r_mini)
extra_train_houses: ${range:400,460}   # encoder-only houses: no episodes, never val_unseen / test
val_frames_per_house: 60
epochs: 22                 # 33 min on the 2 cores (threads=2)
batch_size: 8
lr: 2.0e-3
weight_decay: 1.0e-4
crop: 112                  # train on random crops (same pixel scale as 224 inference, 4x cheaper); null = full frame
class_weight_power: 0.5    # CE weight ~ freq^-power (rare furniture vs walls / floor)
