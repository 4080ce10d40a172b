# Copyright 2026 bipedplan maintainers
# Licensed under the Apache License, Version 2.0 (see LICENSE).
"""The ``bipedplan`` console script and the scenario schema, through the installed entry."""

import json
import math
import os
from pathlib import Path
import shutil
import subprocess
import sys

import pytest
import yaml

from bipedplan_ros.exceptions import ScenarioError
from bipedplan_ros.tools.cli import main
from bipedplan_ros.tools.scenario import load_scenario, parse_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = sorted((ROOT / 'config' / 'scenarios').glob('*.yaml'))
SCRIPT = Path(sys.executable).with_name('bipedplan')
if not SCRIPT.exists():
    SCRIPT = Path(shutil.which('bipedplan') or ROOT / '.venv' / 'bin' / 'bipedplan')
KEYS = ('name', 'omega', 'alpha', 'step_times', 't', 'zmp', 'com', 'com_velocity', 'dcm',
        'capturable', 'residual')


def run(*args, timeout=120) -> subprocess.CompletedProcess:
    """Run the installed console script; return the completed process."""
    env = dict(os.environ, MPLBACKEND='Agg')
    return subprocess.run([str(SCRIPT), *map(str, args)], capture_output=True, text=True,
                          timeout=timeout, env=env)


def test_the_scenarios_of_section_iv_are_all_there() -> None:
    """config/scenarios holds every figure of Section IV and the III-B design."""
    names = {p.stem for p in SCENARIOS}
    assert {'fig3_variable_length', 'fig3_variable_duration', 'fig3_nominal', 'fig4_one_step',
            'fig4_two_steps_k0', 'fig4_two_steps_k05', 'fig6_no_compensation',
            'fig6_x_swing_only', 'fig6_full', 'iiib_three_steps'} <= names


@pytest.mark.parametrize('path', SCENARIOS, ids=[p.stem for p in SCENARIOS])
def test_every_scenario_runs_through_the_console_script(path, tmp_path) -> None:
    """Each scenario file gives a JSON with the contract keys and a PNG figure."""
    out, png = tmp_path / 'plan.json', tmp_path / 'plan.png'
    proc = run('plan', path, '--json', out, '--plot', png)
    assert proc.returncode == 0, proc.stderr
    assert 'Traceback' not in proc.stderr
    data = json.loads(out.read_text())
    for key in KEYS:
        assert key in data, key
    assert data['name'] == path.stem
    assert len(data['alpha']) == len(data['step_times'])
    assert len(data['t']) == len(data['zmp']) == len(data['com']) == len(data['com_velocity'])
    assert all(math.isfinite(x) for x in data['com'])
    if data['capturable']:
        assert data['residual'] < 1e-9
    if 'swing' in yaml.safe_load(path.read_text()):
        assert len(data['equivalent_zmp']) == len(data['t'])
        assert data['uncompensated_error_max'] > 1e-3
    assert png.read_bytes()[:8] == b'\x89PNG\r\n\x1a\n'


def test_json_to_stdout() -> None:
    """``--json -`` writes only the JSON to stdout."""
    proc = run('plan', ROOT / 'config' / 'scenarios' / 'fig4_two_steps_k05.yaml', '--json', '-')
    assert proc.returncode == 0, proc.stderr
    data = json.loads(proc.stdout)
    assert data['alpha'][0] > 0.0 > data['alpha'][1]  # Fig. 4, k = 0.5: forward then back


BASE = {
    'model': {'com_height': 0.3},
    'basis': {'kind': 'cubic', 'double_support': 0.1},
    'initial_state': {'position': 0.05, 'velocity': 0.1},
    'steps': [{'time': 0.4, 'free': 'length'}, {'time': 0.8, 'length': 0.2}],
}

BAD = [
    ('negative height', {'model': {'com_height': -0.8}}, 'com_height', '-0.8'),
    ('zero gravity', {'model': {'com_height': 0.8, 'gravity': 0}}, 'gravity', '0'),
    ('non-increasing times', {'steps': [{'time': 0.4, 'free': 'length'},
                                        {'time': 0.4, 'length': 0.2}]},
     'steps[1].time', '0.4'),
    ('NaN position', {'initial_state': {'position': float('nan')}}, 'position', 'nan'),
    ('window outside its step', {'steps': [{'time': 0.4, 'free': 'length',
                                            'window': [0.3, 0.5]}]},
     'steps[0].window', '0.5'),
    ('unknown key', {'modle': {}}, 'modle', 'unknown key'),
    ('unknown step key', {'steps': [{'time': 0.4, 'lenght': 0.3}]}, 'steps[0].lenght',
     'unknown key'),
    ('bad basis', {'basis': {'kind': 'spline'}}, 'basis.kind', 'spline'),
    ('wrong-size v', {'nullspace': {'v': [1.0, 2.0]}}, 'nullspace.v', '1 entries'),
]


def scenario(changes) -> dict:
    """BASE with top-level keys replaced by ``changes``."""
    data = json.loads(json.dumps(BASE))
    data.update(changes)
    return data


@pytest.mark.parametrize('label,changes,where,value', BAD, ids=[b[0] for b in BAD])
def test_bad_scenarios_raise_scenario_error_naming_key_and_value(label, changes, where,
                                                                 value) -> None:
    """Validation raises ScenarioError whose message names the bad key and value."""
    with pytest.raises(ScenarioError) as info:
        parse_scenario(scenario(changes))
    assert where in str(info.value) and value in str(info.value)


@pytest.mark.parametrize('label,changes,where,value', BAD[:5], ids=[b[0] for b in BAD[:5]])
def test_bad_scenario_exits_non_zero_with_a_message(label, changes, where, value,
                                                    tmp_path) -> None:
    """The console script reports a bad file on stderr, exit status 2, no traceback."""
    path = tmp_path / 'bad.yaml'
    path.write_text(yaml.safe_dump(scenario(changes)).replace('nan', '.nan'))
    proc = run('plan', path)
    assert proc.returncode == 2
    assert proc.stderr.startswith('bipedplan: error:')
    assert where in proc.stderr and value in proc.stderr
    assert 'Traceback' not in proc.stderr


def test_uncapturable_and_missing_files_are_clean_errors(tmp_path, capsys) -> None:
    """A state a free step time cannot absorb, a missing file and bad YAML exit 2 cleanly."""
    data = scenario({'basis': {'kind': 'step'},
                     'initial_state': {'position': 0.05, 'velocity': 2.0},
                     'steps': [{'time': 0.4, 'length': 0.1, 'free': 'time'}]})
    path = tmp_path / 'push.yaml'
    path.write_text(yaml.safe_dump(data))
    assert main(['plan', str(path)]) == 2
    err = capsys.readouterr().err
    assert 'not capturable' in err and 'rho' in err
    assert main(['plan', str(tmp_path / 'missing.yaml')]) == 2
    assert 'missing.yaml' in capsys.readouterr().err
    (tmp_path / 'broken.yaml').write_text('steps: [1, 2\n')
    assert main(['plan', str(tmp_path / 'broken.yaml')]) == 2
    assert 'invalid YAML' in capsys.readouterr().err


def test_plot_and_bench_subcommands_delegate(tmp_path, capsys) -> None:
    """``plot`` hands a plan JSON to the plotting module, ``bench`` its arguments on.

    ``bench`` hands its arguments to the benchmark, whose usage errors keep their exit status.
    """
    out = tmp_path / 'plan.json'
    assert main(['plan', str(ROOT / 'config' / 'scenarios' / 'fig4_one_step.yaml'),
                 '--json', str(out)]) == 0
    png = tmp_path / 'plot.png'
    status = main(['plot', str(out), '--out', str(png)])
    assert status == 0
    assert png.exists() and png.stat().st_size > 10_000
    status = main(['bench', '--help-me'])
    err = capsys.readouterr().err
    assert status == 2 and 'unrecognized arguments: --help-me' in err


def test_loaded_scenarios_state_their_model() -> None:
    """Every shipped scenario states com_height (omega chosen) and validates."""
    for path in SCENARIOS:
        s = load_scenario(path)
        assert s.com_height == pytest.approx(0.30)
        assert 'com_height' in path.read_text()
