"""The vocabulary of the world: semantic classes, colours, materials, room types.

Everything that names a thing in a house (the 27 CM2 / WS-MGMap classes, the attribute words
an instruction may use) is defined once here so the generator, the converter, the semantic
maps and the instruction grammar cannot drift apart.
"""

from __future__ import annotations

# The 27 classes used by CM2 and WS-MGMap, in their id order.
CLASSES: tuple[str, ...] = (
    "void", "chair", "door", "table", "cushion", "sofa", "bed", "plant", "sink", "toilet",
    "tv_monitor", "shower", "bathtub", "counter", "appliances", "structure", "other",
    "free_space", "picture", "cabinet", "chest_of_drawers", "stool", "towel", "fireplace",
    "gym_equipment", "seating", "clothes",
)
CLASS_ID: dict[str, int] = {name: i for i, name in enumerate(CLASSES)}
NUM_CLASSES = len(CLASSES)

# Classes the house shell provides (floor, walls, nothing); furniture covers the other 24.
SHELL_CLASSES = ("void", "structure", "free_space")
OBJECT_CLASSES: tuple[str, ...] = tuple(c for c in CLASSES if c not in SHELL_CLASSES)

# A display colour per class for previews and segmentation images (RGB, 0-255).
CLASS_COLOURS: tuple[tuple[int, int, int], ...] = (
    (0, 0, 0), (230, 25, 75), (60, 180, 75), (255, 225, 25), (0, 130, 200), (245, 130, 48),
    (145, 30, 180), (70, 240, 240), (240, 50, 230), (210, 245, 60), (250, 190, 212),
    (0, 128, 128), (220, 190, 255), (170, 110, 40), (255, 250, 200), (128, 128, 128),
    (128, 0, 0), (235, 235, 235), (170, 255, 195), (128, 128, 0), (255, 215, 180),
    (0, 0, 128), (255, 105, 180), (205, 92, 92), (64, 64, 64), (100, 149, 237), (189, 183, 107),
)

# Colour words in R2R frequency order (docs/design.md "Reference points"), with the linear-ish
# sRGB we paint them in.
COLOURS: dict[str, tuple[int, int, int]] = {
    "white": (236, 236, 232),
    "red": (178, 34, 34),
    "black": (28, 28, 30),
    "blue": (40, 80, 170),
    "brown": (110, 70, 40),
    "green": (46, 125, 50),
    "grey": (128, 128, 128),
    "yellow": (230, 200, 40),
    "purple": (110, 50, 140),
    "gold": (200, 160, 50),
    "orange": (225, 120, 30),
    "pink": (230, 150, 170),
    "beige": (215, 195, 160),
    "silver": (190, 192, 198),
}

# Material words as an instruction says them, keyed by the texture kind that renders them.
MATERIAL_WORDS: dict[str, str] = {
    "glass": "glass",
    "wood": "wooden",
    "leather": "leather",
    "tile": "tiled",
    "marble": "marble",
    "stone": "stone",
    "metal": "metal",
    "brick": "brick",
    "wicker": "wicker",
    "fabric": "fabric",
    "carpet": "carpeted",
}
# Texture kinds that are surfaces rather than attribute-worthy materials.
PLAIN_KINDS = ("plaster", "ceramic", "plastic", "canvas", "foliage", "soil", "paint")
TEXTURE_KINDS: tuple[str, ...] = tuple(MATERIAL_WORDS) + PLAIN_KINDS

SIZE_SHAPE_WORDS = ("double", "large", "small", "long", "round", "tall", "short", "l-shaped", "bunk")

ROOM_TYPES: tuple[str, ...] = (
    "living room", "kitchen", "dining room", "bedroom", "bathroom", "hallway", "office",
    "closet", "laundry",
)

# Landmark types outside the 27 classes, with the class the MP3D 40 -> 27 mapping gives them.
LANDMARKS: dict[str, str] = {
    "rug": "other",
    "refrigerator": "appliances",
    "shelf": "other",
    "floor lamp": "other",
    "mirror": "other",
    "railing": "other",
    "staircase": "free_space",
    "piano": "other",
    "vase": "other",
    "curtain": "other",
    "bookshelf": "other",
    "washing machine": "appliances",
}


def class_id(name: str) -> int:
    """Id of a class name; unknown names raise and list the valid ones."""
    try:
        return CLASS_ID[name]
    except KeyError:
        raise ValueError(f"unknown category {name!r}; expected one of: {', '.join(CLASSES)}") from None
