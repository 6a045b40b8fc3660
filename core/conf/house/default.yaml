# Procedural house sampling (scenes.generate).
min_rooms: 4
max_rooms: 12
# Probability that a house gets a same-category pair that differs only by colour/material,
# in one room or two adjacent rooms (the attribute-disambiguation knob).
pair_prob: 0.8
texture_size: 256
