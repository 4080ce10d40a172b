# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The viewer files of ``config/``.

The RViz config and the Foxglove layout name the topics (and types) the nodes really publish, and
show everything a user looks at.
"""

from __future__ import annotations

import json
from typing import Any

from node_helpers import planner_process, Probe, REPO, sim_process
import yaml

RVIZ = REPO / 'config' / 'bipedplan.rviz'
FOXGLOVE = REPO / 'config' / 'bipedplan_foxglove.json'
#: The message type each RViz display (or tool) of the config shows (or sends).
RVIZ_TYPES = {'rviz_default_plugins/Path': 'nav_msgs/msg/Path',
              'rviz_default_plugins/MarkerArray': 'visualization_msgs/msg/MarkerArray',
              'rviz_default_plugins/Odometry': 'nav_msgs/msg/Odometry',
              'rviz_default_plugins/SetGoal': 'geometry_msgs/msg/PoseStamped'}
#: What a user looks at: every reference, the footsteps, the markers, the measured CoM.
SHOWN = {'zmp_reference': 'nav_msgs/msg/Path', 'com_reference': 'nav_msgs/msg/Path',
         'dcm_reference': 'nav_msgs/msg/Path', 'footsteps': 'nav_msgs/msg/Path',
         'left_foot_reference': 'nav_msgs/msg/Path', 'right_foot_reference': 'nav_msgs/msg/Path',
         'plan_markers': 'visualization_msgs/msg/MarkerArray',
         'com_state': 'nav_msgs/msg/Odometry'}
#: Topics the viewers send to the planner rather than show.
SENT = {'goal_pose': 'geometry_msgs/msg/PoseStamped'}
NAMESPACE = '/viewers'


def _rviz() -> dict[str, Any]:
    """The RViz config as data."""
    return yaml.safe_load(RVIZ.read_text())


def rviz_topics() -> dict[str, tuple[str, dict[str, Any]]]:
    """Topic -> (type, QoS settings) of every display and tool of the RViz config."""
    manager = _rviz()['Visualization Manager']
    found: dict[str, tuple[str, dict[str, Any]]] = {}

    def walk(items: list[dict[str, Any]]) -> None:
        for item in items:
            walk(item.get('Displays', []))
            if 'Topic' in item:
                found[item['Topic']['Value']] = (RVIZ_TYPES[item['Class']], item['Topic'])

    walk(manager['Displays'])
    walk(manager['Tools'])
    return found


def foxglove_topics() -> dict[str, str | None]:
    """Topic -> type (None where the panel does not fix one) the Foxglove layout names."""
    panels = json.loads(FOXGLOVE.read_text())['configById']
    found: dict[str, str | None] = {}
    for panel_id, config in panels.items():
        kind = panel_id.split('!')[0]
        if kind == '3D':
            found.update(dict.fromkeys(config['topics']))
            found[config['publish']['poseTopic']] = 'geometry_msgs/msg/PoseStamped'
        elif kind == 'Plot':
            found.update(dict.fromkeys(p['value'].split('.')[0] for p in config['paths']))
        elif kind.startswith('Diagnostic'):
            found[config['topicToRender']] = 'diagnostic_msgs/msg/DiagnosticArray'
        else:
            raise AssertionError(f'panel {panel_id} not checked by this test')
    return found


def test_viewers_show_every_reference_the_footsteps_markers_and_state_in_world() -> None:
    """Both files show every reference (the feet's included), the footsteps.

    The markers and the CoM state in frame world with the types the nodes use and matching QoS; the
    Foxglove layout also shows /diagnostics and both send goal_pose.
    """
    rviz = rviz_topics()
    assert {name: kind for name, (kind, _) in rviz.items()} == {**SHOWN, **SENT}
    assert _rviz()['Visualization Manager']['Global Options']['Fixed Frame'] == 'world'
    for name, (_, qos) in rviz.items():
        if name in SENT:
            continue
        latched = name != 'com_state'      # the references are reliable, transient local
        assert qos['Reliability Policy'] == ('Reliable' if latched else 'Best Effort'), name
        assert qos['Durability Policy'] == ('Transient Local' if latched else 'Volatile'), name
    foxglove = foxglove_topics()
    assert set(foxglove) == {f'/{name}' for name in {**SHOWN, **SENT}} | {'/diagnostics'}
    three_d = json.loads(FOXGLOVE.read_text())['configById']['3D!bipedplan']
    assert three_d['followTf'] == 'world' and three_d['layers']['grid']['frameId'] == 'world'


def _resolved(name: str) -> str:
    """A viewer's topic name for a robot in NAMESPACE; /diagnostics stays.

    RViz's names are relative, Foxglove's absolute for a robot in the root namespace.
    """
    return name if name == '/diagnostics' else f'{NAMESPACE}/{name.lstrip("/")}'


def test_every_topic_the_viewers_name_is_one_the_nodes_publish_with_that_type(
        tmp_path) -> None:
    """With planner and robot running.

    Every topic either file names has a publisher among them with the type the file says (for the
    one they send: a subscriber, the planner).
    """
    named = [(_resolved(name), kind) for name, (kind, _) in rviz_topics().items()]
    named += [(_resolved(name), kind) for name, kind in foxglove_topics().items()]
    wanted = {topic for topic, _ in named}
    ours = {f'{NAMESPACE}/planner_node', f'{NAMESPACE}/sim_node'}
    planner = planner_process(tmp_path, '-r', f'__ns:={NAMESPACE}')
    sim = sim_process(tmp_path, '-r', f'__ns:={NAMESPACE}')
    probe = Probe('viewers_probe')
    node = probe.node

    def endpoints(topic: str) -> dict[str, set[str]]:
        """Node -> types of our nodes' publishers (subscribers for what is sent)."""
        sent = topic.rsplit('/', 1)[-1] in SENT
        infos = (node.get_subscriptions_info_by_topic(topic) if sent
                 else node.get_publishers_info_by_topic(topic))
        found: dict[str, set[str]] = {}
        for info in infos:
            fqn = f'{info.node_namespace.rstrip("/")}/{info.node_name}'
            if fqn in ours:
                found.setdefault(fqn, set()).add(info.topic_type)
        return found

    try:
        ready = probe.spin_until(lambda: all(endpoints(t) for t in wanted), 30.0)
        assert ready, {t: endpoints(t) for t in wanted if not endpoints(t)}
        for topic, kind in named:           # (Foxglove's 3D panel does not say the type)
            types = set().union(*endpoints(topic).values())
            assert len(types) == 1 and kind in (None, *types), (topic, kind, types)
    finally:
        probe.close()
        codes = planner.stop(), sim.stop()
    assert codes == (0, 0), planner.output() + sim.output()
