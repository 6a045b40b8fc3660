# VLN-CE CMA sizes (also LAW's).
vocab_size: 2504
embed_dim: 50
instr_hidden: 128    # per direction: bidirectional LSTM, 256 per token
rgb_dim: 256
depth_dim: 128
prev_action_dim: 32
hidden: 512          # GRU1 and GRU2
attn_dim: 128        # key / query size of the three attentions
bump: false          # read a blocked FORWARD as its own previous-action token (baselines/imitation.py prev_token); VLN-CE has no such input; docs/results.md "Told of bumps"
