# WS-MGMap at the released code's sizes (GPU): stem 8x8/2 -> 5x5/2 -> 3x3 to 256 x 25 x 25.
name: wsmgmap
stem: [[128, 8, 2, 3], [256, 5, 2, 2], [256, 3, 1, 1]]   # [out, kernel, stride, pad] ConvBR layers
map_channels: 256
branch_channels: 128
hallucination_width: 64
map_vector: 256
vocab_size: 2504
embed_dim: 50
instr_hidden: 128        # per direction (BiLSTM, 256 per token)
rgb_dim: 256
depth_dim: 128
hidden: 512              # GRU1 and GRU2
loc_dim: 128
