"""Why the planner solves again: one value per request, carried to where the plan is published.

A change-of-plan explanation hooks on to this: the request that solved a plan says whether it
was a new goal or a re-plan of the same mission, and what triggered the re-plan.

>>> ReplanReason.MAP.is_replan, ReplanReason.GOAL.is_replan
(True, False)
>>> ReplanReason.MAP.says
'the map changed'
"""

from __future__ import annotations

from enum import Enum


class ReplanReason(str, Enum):
    GOAL = "goal"  # a new goal on goal_pose: not a re-plan
    PATROL = "patrol"  # a patrol set at start-up or by the patrol parameter
    MAP = "map"  # a new map or mask rebuilt the roadmap while a goal or patrol was active
    PARAMETERS = "parameters"  # a cost.*, alternatives.*, roadmap.*, snap_tolerance or start change

    @property
    def is_replan(self) -> bool:
        return self in (ReplanReason.MAP, ReplanReason.PARAMETERS)

    @property
    def says(self) -> str:
        return {ReplanReason.GOAL: "a new goal", ReplanReason.PATROL: "a new patrol",
                ReplanReason.MAP: "the map changed", ReplanReason.PARAMETERS: "a parameter changed"}[self]
