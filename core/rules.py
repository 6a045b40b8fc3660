"""The contact rules a benchmark run is evaluated under, by the names results record.

Two tracks, never mixed in a table: VLN-CE's R2R-CE rule, where a blocked FORWARD slides along
the obstacle (habitat-sim's `allow_sliding`; the default track, under which the paper's numbers
were measured), and the physical rule, where it stops at the obstacle. `env.allow_sliding`
chooses; suite.robot implements both. Kept apart from suite.robot so that the results store and
the tables can name a rule without importing the simulator.
"""

from __future__ import annotations

__all__ = ["RULES", "contact_rule"]

#: sliding: a blocked FORWARD continues along the obstacle; no_sliding: it stops there.
RULES = ("sliding", "no_sliding")


def contact_rule(allow_sliding: bool) -> str:
    """The name results record for `env.allow_sliding`."""
    return RULES[0] if allow_sliding else RULES[1]
