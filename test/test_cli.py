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

import numpy as np
import pytest
from scipy.integrate import quad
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


# ------------------------------------------------ the paper's numbers, derived here
# The scenarios' LIP (com_height 0.3 m) and the paper's formulas, evaluated with scipy
# quad over bases written here: nothing of the package but its console entry point.
G = 9.81
W = math.sqrt(G / 0.3)


def x_u_star(f, t0: float, breaks: list[float]) -> float:
    """x_u*(t0; f) of (5), omega int_t0^inf e^{-omega (s - t0)} f(s) ds, by quad per piece."""
    cuts = [t0] + sorted(b for b in breaks if b > t0) + [math.inf]
    return sum(quad(lambda s: W * math.exp(-W * (s - t0)) * f(s), a, b, epsabs=1e-14,
                    epsrel=1e-13, limit=200)[0] for a, b in zip(cuts, cuts[1:]))


def stable_part(f, t: float, breaks: list[float]) -> float:
    """omega int_0^t e^{-omega (t - s)} f(s) ds: the stable coordinate's response to f."""
    cuts = [0.0] + sorted(b for b in breaks if 0.0 < b < t) + [t]
    return sum(quad(lambda s: W * math.exp(-W * (t - s)) * f(s), a, b, epsabs=1e-14,
                    epsrel=1e-13)[0] for a, b in zip(cuts, cuts[1:]))


def planned(name: str, tmp_path: Path) -> dict:
    """The JSON ``bipedplan plan`` writes for a shipped scenario."""
    out = tmp_path / f'{name}.json'
    assert main(['plan', str(ROOT / 'config' / 'scenarios' / f'{name}.yaml'),
                 '--json', str(out)]) == 0
    return json.loads(out.read_text())


def test_fig4_step_lengths_are_the_papers_closed_forms(tmp_path) -> None:
    """Fig. 4's step lengths from `bipedplan plan` are those of (12) and of IV-B.

    From (0 m, 0.3 m/s): one step at t1 = 0.2 s of alpha = e^{omega t1} (x + v/omega); two
    steps with Delta21 = 0.2 s, alpha = (b [1, e^{-w D}] + k [e^{-w D}, -1]) / (1 +
    e^{-2 w D}), b the one-step length, for k = 0 and 0.5 (forward, then back).
    """
    b = math.exp(W * 0.2) * (0.0 + 0.3 / W)
    assert planned('fig4_one_step', tmp_path)['alpha'] == pytest.approx([b], rel=1e-12)
    e = math.exp(-W * 0.2)
    for k, name in ((0.0, 'fig4_two_steps_k0'), (0.5, 'fig4_two_steps_k05')):
        want = [(b + k * e) / (1 + e * e), (b * e - k) / (1 + e * e)]
        assert planned(name, tmp_path)['alpha'] == pytest.approx(want, rel=1e-10, abs=1e-12)
    assert want[0] > 0.0 > want[1]


QUINTIC = (lambda s: 10 * s**3 - 15 * s**4 + 6 * s**5,              # (24), Fig. 5
           lambda s: 60 * s - 180 * s**2 + 120 * s**3)               # its d2/ds2


def fig6_swing(t: float, f1: float, f2: float) -> tuple[float, float, float]:
    """IV-C's swing foot (x, x'', z) for footholds f0 = 0, f1, f2 at 0.4 s and 0.8 s.

    Phase 1 from above the stance foot f0 down onto f1, phase 2 from f0 over the apex onto
    f2, phase 3 from f1 up to rest above f2 at 1.0 s: the quintic horizontally, straight
    lines vertically (apex 0.05 m).
    """
    q, q2 = QUINTIC
    for start, end, a, b in ((0.0, 0.4, 0.0, f1), (0.4, 0.8, 0.0, f2), (0.8, 1.0, f1, f2)):
        if start <= t < end:
            s, d = (t - start) / (end - start), end - start
            z = {0.0: 1 - s, 0.4: 1 - abs(2 * s - 1), 0.8: s}[start]
            return a + (b - a) * q(s), (b - a) * q2(s) / d**2, 0.05 * z
    return f2, 0.0, 0.05


@pytest.mark.parametrize('name, terms', [('fig6_no_compensation', ()),
                                         ('fig6_x_swing_only', ('x',)),
                                         ('fig6_full', ('x', 'acceleration'))])
def test_fig6_step_lengths_solve_boundedness_of_the_equivalent_zmp(
        name, terms, tmp_path) -> None:
    """Fig. 6's step lengths make the equivalent ZMP (23) bounded from rest and walk 0.4 m.

    p = a1 H(t - 0.4) + a2 H(t - 0.8); (23) with m/M = 6/54 adds (m/M)(p - x_s) and
    (m/M) x_s'' z_s / g (z_s'' = 0: straight lines); x_u*(0; p_eq) = 0 and a1 + a2 = 0.4
    solved here; with every term the two-mass total ZMP (21) is the designed one.
    """
    k = 6.0 / 54.0

    def p_eq(t: float, a1: float, a2: float) -> float:
        p = a1 * (t >= 0.4) + a2 * (t >= 0.8)
        x, x_acc, z = fig6_swing(t, a1, a1 + a2)
        return (p + (k * (p - x) if 'x' in terms else 0.0)
                + (k * x_acc * z / G if 'acceleration' in terms else 0.0))

    breaks = [0.2, 0.4, 0.6, 0.8, 1.0]
    rows = [x_u_star(lambda t, a=a: p_eq(t, *a), 0.0, breaks) for a in ((1, 0), (0, 1))]
    want = np.linalg.solve([rows, [1.0, 1.0]], [0.0, 0.4])
    data = planned(name, tmp_path)
    assert data['alpha'] == pytest.approx(want, rel=1e-8, abs=1e-10)
    assert want[0] < 0.0 < want[1]                   # from rest: first a step back
    if len(terms) == 2:
        assert data['total_zmp_error_max'] < 1e-9 < 1e-3 < data['uncompensated_error_max']


def test_iiib_design_is_the_square_system_of_boundedness_velocity_and_distance(
        tmp_path) -> None:
    """III-B's three step lengths solve C alpha = b, built here from the paper's conditions.

    Constant/cubic/constant bases over [0.1, 0.3], [0.5, 0.7], [0.9, 1.1] s: x_u*(0; p) =
    x + v/omega = 0 (from rest), the bounded CoM's velocity omega (x_u - x_s) / 2 at T =
    1.2 s is 0, and the lengths sum to L = 0.6 m; the first step comes out backward.
    """
    def cubic(t: float, a: float, b: float) -> float:
        s = min(max((t - a) / (b - a), 0.0), 1.0)
        return 3 * s * s - 2 * s**3

    windows = [(0.1, 0.3), (0.5, 0.7), (0.9, 1.1)]
    breaks = [x for window in windows for x in window]
    bases = [lambda t, w=w: cubic(t, *w) for w in windows]
    c_mat = [[x_u_star(u, 0.0, breaks) for u in bases],
             [W / 2 * (x_u_star(u, 1.2, breaks) - stable_part(u, 1.2, breaks)) for u in bases],
             [1.0, 1.0, 1.0]]
    want = np.linalg.solve(c_mat, [0.0, 0.0, 0.6])
    assert planned('iiib_three_steps', tmp_path)['alpha'] == pytest.approx(want, rel=1e-8)
    assert want[0] < 0.0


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
