# VLN-CE Seq2Seq sizes (learned embeddings instead of GloVe-50).
vocab_size: 2504     # VLN-CE's vocabulary size; ids beyond it map to UNK
embed_dim: 50
instr_hidden: 128    # LSTM, final state
rgb_dim: 256         # linear on the frozen U-Net's pooled bottleneck
depth_dim: 128       # on the frozen DepthEncoder's 128-d vector
hidden: 512          # GRU
bump: false          # read a blocked FORWARD as its own previous-action token (baselines/imitation.py prev_token); VLN-CE has no such input; docs/results.md "Told of bumps"
