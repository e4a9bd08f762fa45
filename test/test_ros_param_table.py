"""Parameters declared once (issue 23): both nodes declare exactly the rows of
``ros/param_table.py`` (type, default, description, read-only, range), the table's "re-plans"
column is the planner's rule, and ``config/planner.yaml`` / ``config/explainer.yaml`` hold every
parameter with a value the table accepts (its default where the default is fixed)."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml
from rclpy.parameter import Parameter

from explainable_nav.ros.param_table import COMPUTED, PARAMETERS, check_value
from explainable_nav.ros.params import FLOAT_RANGES, INTEGER_RANGES

REPO = Path(__file__).resolve().parents[1]
ROS_OWN = {"use_sim_time", "start_type_description_service"}  # rclpy declares these itself
TYPE_OF = {"string": Parameter.Type.STRING, "bool": Parameter.Type.BOOL, "int": Parameter.Type.INTEGER,
           "double": Parameter.Type.DOUBLE, "string[]": Parameter.Type.STRING_ARRAY,
           "int[]": Parameter.Type.INTEGER_ARRAY}


@pytest.fixture
def nodes(rclpy_context):
    from explainable_nav.ros.explainer_node import ExplainerNode
    from explainable_nav.ros.planner_node import PlannerNode

    made = {"planner": PlannerNode(context=rclpy_context), "explainer": ExplainerNode(context=rclpy_context)}
    yield made
    for n in made.values():
        n.close()
        n.destroy_node()


def test_each_node_declares_exactly_its_rows(nodes):
    for kind, node in nodes.items():
        rows = PARAMETERS[kind]
        assert set(node._parameters) - ROS_OWN == set(rows), kind
        for name, row in rows.items():
            p, d = node.get_parameter(name), node.describe_parameter(name)
            assert p.type_ == TYPE_OF[row.type], name
            assert (d.description, d.read_only) == (row.description, row.read_only), name
            if row.default is not COMPUTED:
                assert list(p.value) == row.default if row.type.endswith("[]") else p.value == row.default, name
            if row.range is not None:
                [r] = d.floating_point_range if row.type == "double" else d.integer_range
                assert (r.from_value, r.to_value) == row.range, name


def test_the_replans_column_is_the_planner_s_rule():
    from explainable_nav.ros.planner_params import replans

    # what changes a plan: its prices and alternatives, the roadmap, how poses snap, the start, the patrol
    rule = ("cost.", "alternatives.", "roadmap.", "snap_tolerance")
    for name, row in PARAMETERS["planner"].items():
        assert row.replans == (name.startswith(rule) or name in ("start", "patrol")), name
        assert replans({name: None}) == row.replans, name  # the planner reads the column itself
    assert not any(r.replans for r in PARAMETERS["explainer"].values())


def test_descriptor_ranges_come_from_the_table():
    ranged = {n: r.range for rows in PARAMETERS.values() for n, r in rows.items() if r.range}
    assert {**FLOAT_RANGES, **INTEGER_RANGES} == ranged


def _flat(tree: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in tree.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def test_every_parameter_file_in_config_is_one_of_the_two_checked_here():
    holding = sorted(p.relative_to(REPO).as_posix() for p in (REPO / "config").rglob("*.yaml")
                     if "ros__parameters" in p.read_text())
    assert holding == ["config/explainer.yaml", "config/planner.yaml"], holding


@pytest.mark.parametrize("kind", ["planner", "explainer"])
def test_the_config_yaml_holds_every_parameter_with_a_value_the_table_accepts(kind):
    data = yaml.safe_load((REPO / "config" / f"{kind}.yaml").read_text())
    [values] = [_flat(v["ros__parameters"]) for k, v in data.items() if k.endswith(kind)]
    assert set(values) == set(PARAMETERS[kind]), set(values) ^ set(PARAMETERS[kind])
    for name, value in values.items():
        assert check_value(kind, name, value) is None, check_value(kind, name, value)
        row = PARAMETERS[kind][name]
        if row.default is not COMPUTED:
            assert value == row.default, f"config/{kind}.yaml: {name}: {value!r}, the default is {row.default!r}"


@pytest.mark.parametrize("name, value, words", [
    ("snap_tolerance", 0.0, "must be a finite number >= 0.001"),
    ("roadmap.area_values", ["a"], "give a int[]"),
    ("record", "yes", "give a bool"),
    ("no_such", 1, "not a parameter of the planner"),
])
def test_a_yaml_value_that_drifts_is_caught_with_one_message(name, value, words):
    assert words in check_value("planner", name, value)
