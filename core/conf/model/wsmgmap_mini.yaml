# WS-MGMap at CPU size (the default; every released WS-MGMap checkpoint): a 1x1 channel reduction before the
# strided stem and 64-channel maps; same structure as model/wsmgmap.yaml.
name: wsmgmap_mini
stem: [[16, 1, 1, 0], [32, 4, 2, 1], [64, 3, 2, 1], [64, 3, 1, 1]]
map_channels: 64
branch_channels: 32
hallucination_width: 32
map_vector: 128
vocab_size: 2504
embed_dim: 50
instr_hidden: 64
rgb_dim: 128
depth_dim: 64
hidden: 256
loc_dim: 64
