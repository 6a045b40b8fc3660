"""core: the neutral bottom layer every package may import and that imports none of them.

It holds what several layers share and no layer owns: the Hydra configuration root and the
command-line helpers (core.config, configs in core/conf/), the name registry (core.registry),
the action set and the bump rule (core.actions), the contact-rule names (core.rules) and file hashing (core.io).
"""
