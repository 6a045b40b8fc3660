"""The suite's Hydra resolvers that depend on the agents: ${variant_tag:${agent}} and
${variant_name:${agent}}.

An agent with ablation options declares them as a class attribute ``config_group`` (the config
group holding them, e.g. ``wsmgmap``) and a ``variant_name(options)`` function; the resolvers
find the agent by name in the registry, so the suite never names an agent family. Imported by
``suite/__init__.py`` so that every config composed after ``import suite...`` resolves.
"""

from __future__ import annotations

from typing import Any

from omegaconf import OmegaConf

from core.registry import UnknownName
from suite.agents import find_agent

__all__ = ["variant_of"]


def variant_of(agent: Any, root: Any) -> str:
    """The results-store variant of `agent` under the config `root` ('default' unless the
    agent declares a config group of options and the config holds it)."""
    try:
        factory = find_agent(str(agent))
    except UnknownName:
        return "default"  # the run refuses an unknown agent in one line, later
    group = getattr(factory, "config_group", None)
    if group is None or group not in root:
        return "default"
    return factory.variant_name(dict(root[group]))


def _variant_tag(agent: Any, *, _root_: Any) -> str:
    """${variant_tag:${agent}}: '' for an agent's default variant, else '_' + the changed
    options ('_map-fine'), so each variant trains into its own run directory and checkpoint file."""
    v = variant_of(agent, _root_)
    return "" if v == "default" else "_" + v.replace("=", "-").replace(",", "_")


def _variant_name(agent: Any, *, _root_: Any) -> str:
    """${variant_name:${agent}}: the results-store variant of a run ('default', 'map=fine', ...)."""
    return variant_of(agent, _root_)


if not OmegaConf.has_resolver("variant_tag"):
    OmegaConf.register_new_resolver("variant_tag", _variant_tag)
    OmegaConf.register_new_resolver("variant_name", _variant_name)
