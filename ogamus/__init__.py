"""ogamus: online grounding of PDDL planning domains in unknown environments (Lamanna et al., KR 2022)."""

__version__ = "0.1.0"
