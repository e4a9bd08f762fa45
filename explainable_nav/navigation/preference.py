"""check-preference: is the robot's plan the best one for the user's cost profile?

The study's participants did this by hand: the robot plans with *its* profile; the
participant judges the plan with *theirs*. ``score`` = the user's optimal cost / the
robot plan's cost under the user's profile (1 = nothing to gain); ``aligned`` = the
same policy, or a cost within 1e-5 (the study's answer key).

Under a user profile given in prices (dollars per unit), a cost is in dollars (plus
the tiny per-step offset), so ``gain["cost"]`` is what the user would save.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from explainable_nav.core.policy import Policy, evaluate
from explainable_nav.core.results import Plan
from explainable_nav.navigation.builder import NavProblem, build
from explainable_nav.navigation.profiles import Profile

ALIGNED_TOLERANCE = 1e-5


@dataclass(frozen=True)
class PreferenceCheck:
    """The robot's plan and the user's best plan, both evaluated under the user's profile."""

    user: NavProblem
    robot: Plan
    best: Plan
    aligned: bool
    score: float

    @property
    def gain(self) -> dict[str, float]:
        """Robot's value - best plan's value per QA in stated units (per round for a patrol),
        and ``cost``: robot cost - best cost under the user's profile (> 0: the user gains)."""
        rv, _ = self.user.values(self.robot)
        bv, _ = self.user.values(self.best)
        out = {q: rv[q] - bv[q] for q in self.user.mdp.qa_names}
        out["cost"] = self.user.cost(self.robot) - self.user.cost(self.best)
        return out


def user_problem(robot: NavProblem, profile: Profile) -> NavProblem:
    """The robot's mission and map with the user's profile."""
    return build(robot.nav, dataclasses.replace(robot.mission, profile=profile), robot.domain)


def transfer(policy: Policy, source: NavProblem, target: NavProblem) -> Policy:
    """The same decisions in another problem built from the same map and mission."""
    return Policy.from_actions(target.mdp, policy.as_dict(source.mdp, only_reachable=False))


def check_preference(robot: NavProblem, profile: Profile, robot_policy: Policy | None = None,
                     best_policy: Policy | None = None) -> PreferenceCheck:
    """Compare the robot's plan (default: optimal for its own profile) with the user's optimum.

    ``best_policy``: a known user-optimal policy in the user's problem (e.g. a stored one);
    default: solve.
    """
    from explainable_nav.core.solve import optimal_plan

    user = user_problem(robot, profile)
    if robot_policy is None:
        robot_policy = optimal_plan(robot.mdp).policy
    mine = transfer(robot_policy, robot, user)
    robot_plan = Plan(mine, evaluate(user.mdp, mine))
    if best_policy is None:
        best = optimal_plan(user.mdp)
    else:
        best = Plan(best_policy, evaluate(user.mdp, best_policy))
    aligned = mine.same_as(user.mdp, best.policy) or abs(robot_plan.cost - best.cost) <= ALIGNED_TOLERANCE
    score = best.cost / robot_plan.cost if robot_plan.cost > 0 else 1.0
    return PreferenceCheck(user, robot_plan, best, aligned, score)
