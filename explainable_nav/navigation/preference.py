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
    """The robot's mission and map with the user's profile (a patrol in the robot's model, the
    round graph or the clocked one, so its plans transfer state by state)."""
    model = "rounds" if robot.rounds is not None else "clock"
    return build(robot.nav, dataclasses.replace(robot.mission, profile=profile), robot.domain, patrol_model=model)


def transfer(policy: Policy, source: NavProblem, target: NavProblem) -> Policy:
    """The same decisions in another problem built from the same map and mission."""
    return Policy.from_actions(target.mdp, policy.as_dict(source.mdp, only_reachable=False))


def check_preference(robot: NavProblem, profile: Profile, robot_policy: Policy | None = None,
                     best_policy: Policy | None = None) -> PreferenceCheck:
    """Compare the robot's plan (default: optimal for its own profile) with the user's optimum.

    ``best_policy``: a known user-optimal policy in the user's problem (e.g. a stored one);
    default: solve. A patrol on the round graph (:mod:`~explainable_nav.navigation.rounds`) is
    solved as its explanation is, for the cheapest round (the engine's average-cost optimum there
    would be the cheapest per move), and its costs are compared per round.
    """
    from explainable_nav.navigation.rounds import best_plan

    user = user_problem(robot, profile)
    if robot_policy is None:
        robot_policy = best_plan(robot).policy
    mine = transfer(robot_policy, robot, user)
    robot_plan = Plan(mine, evaluate(user.mdp, mine))
    best = best_plan(user) if best_policy is None else Plan(best_policy, evaluate(user.mdp, best_policy))
    if user.rounds is not None:  # per step, rounds of other lengths are not comparable: per round
        mine_cost, best_cost = user.cost(robot_plan), user.cost(best)
    else:  # the study's answer key compares the engine's costs (per step for its clocked patrols)
        mine_cost, best_cost = robot_plan.cost, best.cost
    aligned = mine.same_as(user.mdp, best.policy) or abs(mine_cost - best_cost) <= ALIGNED_TOLERANCE
    score = best_cost / mine_cost if mine_cost > 0 else 1.0
    return PreferenceCheck(user, robot_plan, best, aligned, score)
