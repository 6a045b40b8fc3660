# Depth ResNet pretrained to predict the egocentric navigable patch (nav grid) in front of the camera.
name: depth
width: 16
out_dim: 128               # VLN-CE's depth embedding size
blocks: [1, 1, 1, 1]
ego_cells: 32
ego_res: 0.2               # metres per patch cell (32 x 0.2 = 6.4 m ahead, +-3.2 m sideways)
frames_per_house: 200
extra_train_houses: []     # encoder-only house seeds, as encoder=unet
val_frames_per_house: 60
epochs: 15
batch_size: 32
lr: 1.0e-3
weight_decay: 1.0e-4
