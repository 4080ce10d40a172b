# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""What a new user trips over in scenario files, ``bipedplan plan|plot`` and the one-step API.

Regressions of issue 15, items 5-8, each through the command line or the public API.
"""

import json
import math
from pathlib import Path

import pytest
import yaml

from bipedplan_ros.tools.cli import main
from bipedplan_ros.tools.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]

STILL = {
    'model': {'com_height': 0.3},
    'basis': {'kind': 'step'},
    'initial_state': {'position': 0.05, 'velocity': 0.1},
    'steps': [{'time': 0.4, 'length': 0.3}],
}


def write(tmp_path: Path, changes: dict, text: str | None = None) -> Path:
    """A scenario file: STILL with top-level keys replaced (or the given YAML text)."""
    data = json.loads(json.dumps(STILL))
    data.update(changes)
    path = tmp_path / 'scenario.yaml'
    path.write_text(text if text is not None else yaml.safe_dump(data))
    return path


def plan_error(capsys, path: Path) -> str:
    """Run ``bipedplan plan path`` expecting exit 2; return its one-line stderr."""
    assert main(['plan', str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith('bipedplan: error: ') and err.count('\n') == 1, err
    assert 'Traceback' not in err
    return err


def test_numbers_yaml_reads_as_strings_are_numbers(tmp_path) -> None:
    """``sample_period: 1e-3`` (a string in YAML 1.1) is the number 0.001 a person wrote."""
    text = ('model: {com_height: 0.3}\ninitial_state: {position: 0.05, velocity: 1e-1}\n'
            'steps:\n  - {time: 4e-1, length: 0.3}\n'
            'output: {duration: 1.0, sample_period: 1e-3}\n')
    assert yaml.safe_load(text)['output']['sample_period'] == '1e-3'
    s = load_scenario(write(tmp_path, {}, text))
    assert s.sample_period == 0.001 and s.velocity == 0.1 and s.steps[0].time == 0.4


def test_a_string_that_is_no_number_is_named_by_its_key(tmp_path, capsys) -> None:
    """A numeric key given text names the key and the text."""
    path = write(tmp_path, {'output': {'sample_period': 'fast'}})
    err = plan_error(capsys, path)
    assert 'output.sample_period: must be a number' in err and "'fast'" in err


@pytest.mark.parametrize('changes,key', [
    ({'initial_state': {'position': 1.0e300, 'velocity': 0.1}}, 'initial_state.position'),
    ({'initial_state': {'position': 0.0, 'velocity': -1.0e5}}, 'initial_state.velocity'),
    ({'initial_zmp': 2.0e4}, 'initial_zmp'),
    ({'steps': [{'time': 0.4, 'length': 1.0e6}]}, 'steps[0].length'),
    ({'steps': [{'time': 1.0e9, 'length': 0.3}]}, 'steps[0].time'),
    ({'output': {'duration': 1.0e7}}, 'output.duration'),
    ({'model': {'com_height': 1e-12}}, 'model.com_height'),
    ({'model': {'omega': 1e8}}, 'model.omega'),
], ids=['position', 'velocity', 'zmp', 'length', 'time', 'duration', 'height', 'omega'])
def test_absurd_magnitudes_are_refused_naming_the_key(tmp_path, capsys, changes, key) -> None:
    """Values far beyond any robot (1e300 m, 1e9 s, ...) exit 2 naming the key and limit."""
    err = plan_error(capsys, write(tmp_path, changes))
    assert f'error: {key}: ' in err and 'absurd' in err


def test_a_diverging_com_sampled_too_long_is_refused_not_null(tmp_path, capsys) -> None:
    """A fixed ZMP sampled for 200 s overflows: exit 2 naming output.duration, no JSON."""
    out = tmp_path / 'plan.json'
    path = write(tmp_path, {'output': {'duration': 200.0, 'sample_period': 0.01}})
    assert main(['plan', str(path), '--json', str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith('bipedplan: error: output.duration: ') and 'overflows' in err
    assert not out.exists()
    # The limit it names is one that works, and its samples are all finite.
    limit = float(err.rsplit('at most ', 1)[1].split()[0])
    path = write(tmp_path, {'output': {'duration': limit, 'sample_period': 0.01}})
    assert main(['plan', str(path), '--json', str(out)]) == 0
    data = json.loads(out.read_text())
    assert all(math.isfinite(x) for x in data['com'] + data['dcm'] + data['com_velocity'])


def test_plot_of_a_scenario_file_says_to_plan_it_first(tmp_path, capsys) -> None:
    """``bipedplan plot SCENARIO.yaml`` says it is a scenario and what to run, not a JSON error."""
    path = write(tmp_path, {})
    assert main(['plot', str(path), '--out', str(tmp_path / 'x.png')]) == 2
    err = capsys.readouterr().err
    assert err.startswith('bipedplan: error: ') and 'Expecting value' not in err
    assert 'scenario file' in err and 'bipedplan plan' in err
    (tmp_path / 'list.json').write_text('[1, 2]')
    assert main(['plot', str(tmp_path / 'list.json'), '--out', str(tmp_path / 'x.png')]) == 2
    assert 'has no t, zmp, com' in capsys.readouterr().err
    assert not (tmp_path / 'x.png').exists()


def test_json_and_plot_both_create_a_missing_folder(tmp_path) -> None:
    """``--json`` into a missing folder creates it, as ``--plot`` does."""
    out, png = tmp_path / 'a' / 'b' / 'plan.json', tmp_path / 'c' / 'd' / 'plan.png'
    path = write(tmp_path, {'output': {'duration': 1.0}})
    assert main(['plan', str(path), '--json', str(out), '--plot', str(png)]) == 0
    assert json.loads(out.read_text())['t'][-1] == pytest.approx(1.0)
    assert png.read_bytes()[:4] == b'\x89PNG'


def test_standing_still_needs_no_step_and_is_capturable(tmp_path, capsys) -> None:
    """Nothing to capture: variable_step_time is capturable with no step; the CLI says so."""
    from bipedplan_ros import PiecewisePolynomial, variable_step_time
    from bipedplan_ros.core.basis import step_basis

    still = variable_step_time(step_basis(0.4), 0.3, 5.0, 0.0, 0.0)
    assert still.capturable and still.step_time is None and still.basis is None
    assert 'no step is needed' in still.reason and still.ratio == 0.0
    over_foot = variable_step_time(step_basis(0.4), 0.3, 5.0, 0.1, 0.0,
                                   others=PiecewisePolynomial.constant(0.1))
    assert over_foot.capturable and 'no step is needed' in over_foot.reason
    path = write(tmp_path, {'initial_state': {'position': 0.0, 'velocity': 0.0},
                            'steps': [{'time': 0.4, 'length': 0.3, 'free': 'time'}]})
    out = tmp_path / 'plan.json'
    assert main(['plan', str(path), '--json', str(out)]) == 0
    summary = capsys.readouterr().out
    assert 'capturable = True' in summary and 'step 0 is not taken' in summary
    data = json.loads(out.read_text())
    assert data['capturable'] and data['alpha'] == [0.0] and set(data['com']) == {0.0}


def test_a_repeated_constraint_is_consistent_not_singular(tmp_path, capsys) -> None:
    """``[boundedness, boundedness]`` over two free lengths solves like one boundedness row."""
    steps = [{'time': 0.2, 'free': 'length'}, {'time': 0.4, 'free': 'length'}]
    plans = []
    for constraints in (['boundedness'], ['boundedness', 'boundedness']):
        out = tmp_path / f'{len(constraints)}.json'
        path = write(tmp_path, {'steps': steps, 'constraints': constraints})
        assert main(['plan', str(path), '--json', str(out)]) == 0, capsys.readouterr().err
        plans.append(json.loads(out.read_text()))
    assert plans[1]['alpha'] == pytest.approx(plans[0]['alpha'], abs=1e-12)
    assert plans[1]['rank'] == 1 and plans[1]['nullspace_dim'] == 1
    assert plans[1]['residual'] < 1e-12


def test_a_step_far_ahead_says_it_has_no_effect(tmp_path, capsys) -> None:
    """A free step 200 s (or 100 s) ahead: the API's clear message, not 'singular (rank 0)'."""
    from bipedplan_ros import variable_step_length
    from bipedplan_ros.core.basis import step_basis
    from bipedplan_ros.exceptions import DesignError

    for time in (200.0, 100.0):
        with pytest.raises(DesignError, match='the free step has (almost )?no effect'):
            variable_step_length(step_basis(time), 5.7, 0.0, 0.3)
        err = plan_error(capsys, write(tmp_path, {'steps': [{'time': time, 'free': 'length'}]}))
        assert 'no effect' in err and 'singular' not in err


def test_a_k_replaced_within_the_bounds_is_said_in_the_summary(tmp_path, capsys) -> None:
    """Bounds that move the requested k to the nearest feasible design: the summary says so."""
    steps = [{'time': 0.2, 'free': 'length', 'bounds': [0.0, 0.2]},
             {'time': 0.4, 'free': 'length', 'bounds': [-0.1, 0.1]}]
    path = write(tmp_path, {'steps': steps, 'nullspace': {'k': 0.5}})
    assert main(['plan', str(path)]) == 0
    summary = capsys.readouterr().out
    assert 'nullspace.k = [0.5]' in summary and 'nearest feasible' in summary
    assert 'method: bounded' in summary and 'steps[0] at its upper bound' in summary
    # The same k within wide bounds is what was asked for: nothing to say.
    steps = [dict(step, bounds=[-1.0, 1.0]) for step in steps]
    assert main(['plan', str(write(tmp_path, {'steps': steps, 'nullspace': {'k': 0.5}}))]) == 0
    assert 'note' not in capsys.readouterr().out


def test_design_result_keeps_the_unbounded_choice() -> None:
    """solve_design with bounds reports the choice it replaced; without bounds there is none."""
    import numpy as np

    from bipedplan_ros.core.design import solve_design

    C, b = np.array([[1.0, 1.0]]), np.array([1.0])
    free = solve_design(C, b, v=[1.0, 0.0])
    assert free.unbounded is None
    held = solve_design(C, b, v=[1.0, 0.0], lower=0.0, upper=0.8)
    np.testing.assert_allclose(held.unbounded, free.alpha, atol=1e-12)
    np.testing.assert_allclose(held.alpha, [0.8, 0.2], atol=1e-12)
    assert held.method == 'bounded' and held.active_upper == (0,)
