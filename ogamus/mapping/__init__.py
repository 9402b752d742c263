"""Occupancy map from depth, A* path planning, the motion compiler (navigator) and exploration."""

from ogamus.mapping.config import MapConfig
from ogamus.mapping.errors import GoalUnreachable, MappingError
from ogamus.mapping.explore import (
    EXPLORERS,
    Explorer,
    ExplorerConfig,
    FrontierExplorer,
    FrontierExplorerConfig,
    RandomExplorer,
    RandomExplorerConfig,
)
from ogamus.mapping.navigation import (
    NavigationGoal,
    NavigationStep,
    Navigator,
    NavigatorConfig,
    NavStatus,
    face_target,
    goal_region,
    look_around_actions,
    plan_path,
    segment_clear,
)
from ogamus.mapping.occupancy import FREE, OCCUPIED, UNKNOWN, OccupancyMap
from ogamus.mapping.search import Cell, astar, path_length, reachable_mask
from ogamus.mapping.semantic import (
    Candidate,
    GoalDirectedExplorer,
    SemanticExplorer,
    SemanticExplorerConfig,
)

__all__ = [
    "EXPLORERS",
    "FREE",
    "OCCUPIED",
    "UNKNOWN",
    "Candidate",
    "Cell",
    "Explorer",
    "ExplorerConfig",
    "FrontierExplorer",
    "FrontierExplorerConfig",
    "GoalDirectedExplorer",
    "GoalUnreachable",
    "MapConfig",
    "MappingError",
    "NavStatus",
    "NavigationGoal",
    "NavigationStep",
    "Navigator",
    "NavigatorConfig",
    "OccupancyMap",
    "RandomExplorer",
    "RandomExplorerConfig",
    "SemanticExplorer",
    "SemanticExplorerConfig",
    "astar",
    "face_target",
    "goal_region",
    "look_around_actions",
    "path_length",
    "plan_path",
    "reachable_mask",
    "segment_clear",
]
