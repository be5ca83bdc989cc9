"""Robot configurations: the seven files load, values are sane, bad files fail clearly."""

import math
import pathlib

import numpy as np
import pytest
import yaml

from act_interface.errors import ConfigError
from act_interface.robot import CONFIG_DIR, available_configs, load_config

KINDS = {'cartesian_1axis': ('cartesian', 1), 'cartesian_2axis': ('cartesian', 2),
         'cartesian_3axis': ('cartesian', 3), 'scara_4axis': ('scara', 4),
         'articulated_5axis': ('articulated', 5), 'articulated_6axis': ('articulated', 6),
         'articulated_7axis': ('articulated', 7)}


def test_available_configs_are_the_seven_in_order():
    assert available_configs() == list(KINDS)


@pytest.mark.parametrize('name', list(KINDS))
def test_config_loads_with_consistent_values(name):
    cfg = load_config(name)
    kind, n = KINDS[name]
    assert (cfg.name, cfg.kind, cfg.axis_num) == (name, kind, n)
    assert len(cfg.joints) == n and cfg.home.shape == (n,)
    assert cfg.urdf_path.is_file() and cfg.urdf_path.is_absolute()
    lim = cfg.joint_soft_limits
    assert np.all(lim[:, 0] < lim[:, 1])
    assert np.all(cfg.hard_limits[:, 0] <= lim[:, 0]) and np.all(lim[:, 1] <= cfg.hard_limits[:, 1])
    assert np.all((lim[:, 0] <= cfg.home) & (cfg.home <= lim[:, 1]))
    assert np.all(cfg.max_speeds > 0) and np.all(cfg.min_accel_times > 0)
    assert np.all(cfg.max_jerks > 0) and np.all(cfg.max_efforts > 0)
    np.testing.assert_allclose(cfg.max_accels, cfg.max_speeds / cfg.min_accel_times)
    assert cfg.cmd_cycle_ms > 0 and cfg.queue_depth >= 1
    assert cfg.manufacturer and cfg.type_name
    assert cfg.cart_soft_limits.shape == (3, 2)
    assert cfg.gripper is not None and len(cfg.gripper.joints) == 2
    if kind == 'articulated':
        assert all(j.kind == 'revolute' for j in cfg.joints)
    if kind == 'cartesian':
        assert all(j.kind == 'prismatic' for j in cfg.joints)
    if kind == 'scara':
        assert cfg.joint_kinds == ['revolute', 'revolute', 'prismatic', 'revolute']
    if n == 7:
        assert cfg.shoulder_link and cfg.elbow_link and cfg.wrist_link
    with pytest.raises(ValueError):
        cfg.home[0] = 1.0   # shared arrays are read-only


def test_units_are_converted_to_si():
    cfg = load_config('scara_4axis')
    j1, j3 = cfg.joints[0], cfg.joints[2]
    assert j1.soft_upper == pytest.approx(math.radians(130))
    assert j1.max_speed == pytest.approx(math.radians(300))
    assert (j3.soft_lower, j3.soft_upper) == (pytest.approx(-0.2), 0.0)
    assert j3.max_speed == pytest.approx(1.1)
    assert cfg.home[2] == pytest.approx(-0.1)
    assert cfg.max_speed_cartesian == (pytest.approx(2.0), pytest.approx(math.radians(720)))
    np.testing.assert_allclose(cfg.cart_soft_limits[2], [0.0, 0.485])


def test_gripper_ratio_position():
    g = load_config('articulated_6axis').gripper
    assert g.position(0) == g.closed == 0.0
    assert g.position(100) == pytest.approx(g.open) == pytest.approx(0.02)
    assert g.position(25) == pytest.approx(0.005)
    assert g.ratio(g.position(37.0)) == pytest.approx(37.0)


def test_unknown_name_lists_the_alternatives():
    with pytest.raises(ConfigError) as ei:
        load_config('delta_robot')
    assert 'articulated_6axis' in str(ei.value)


# ---------------------------------------------------------------- bad files
def _edited(tmp_path, mutate, name='articulated_6axis') -> str:
    """A shipped config, changed by ``mutate``, written to a file (its path)."""
    data = yaml.safe_load((CONFIG_DIR / f'{name}.yaml').read_text())
    data['urdf'] = str(CONFIG_DIR / data['urdf'])
    mutate(data)
    p = pathlib.Path(tmp_path) / 'edited.yaml'
    p.write_text(yaml.safe_dump(data))
    return str(p)


def _bad(tmp_path, mutate, name='articulated_6axis'):
    with pytest.raises(ConfigError) as ei:
        load_config(_edited(tmp_path, mutate, name))
    return ei.value


def _load(tmp_path, mutate, name='articulated_6axis'):
    return load_config(_edited(tmp_path, mutate, name))


def test_missing_required_key(tmp_path):
    e = _bad(tmp_path, lambda d: d.pop('urdf'))
    assert e.key == 'urdf' and e.value is None and 'missing' in str(e)
    e = _bad(tmp_path, lambda d: d['frames'].pop('flange_link'))
    assert e.key == 'frames.flange_link' and 'missing' in str(e)


def test_left_out_values_get_their_documented_defaults(tmp_path):
    # every key but urdf and the chain has a default derived from the URDF
    full = load_config('articulated_6axis')
    cfg = _load(tmp_path, lambda d: d.pop('queue_depth'))
    assert cfg.queue_depth == 16
    cfg = _load(tmp_path, lambda d: d['joints'][2].pop('max_speed'))
    assert cfg.joints[2].max_speed == pytest.approx(4.4)   # the URDF velocity, rad/s
    assert cfg.joints[1] == full.joints[1]
    cfg = _load(tmp_path, lambda d: [d.pop(k) for k in list(d) if k not in ('urdf', 'frames')])
    assert (cfg.kind, cfg.axis_num, cfg.name) == ('articulated', 6, 'articulated_6axis')
    assert cfg.joint_names == full.joint_names and cfg.gripper is None
    np.testing.assert_allclose(cfg.hard_limits, full.hard_limits)
    np.testing.assert_allclose(cfg.joint_soft_limits, full.hard_limits)   # the URDF limits
    assert np.all(cfg.min_accel_times == 0.2) and cfg.cmd_cycle_ms == 4
    np.testing.assert_allclose(cfg.max_jerks, 4 * cfg.max_speeds / 0.2 ** 2)
    assert np.all(cfg.home == 0.0)
    assert (cfg.shoulder_link, cfg.elbow_link, cfg.wrist_link) == ('link2', 'link3', 'link5')
    box = cfg.cart_soft_limits
    assert box[2, 0] == 0.0 and np.all(box[:, 1] > 0.7) and np.all(box[:2, 0] < -0.7)


def test_wrong_type(tmp_path):
    def m(d):
        d['joints'][1]['max_speed'] = 'fast'
    e = _bad(tmp_path, m)
    assert e.key == 'joints[1].max_speed' and e.value == 'fast' and 'number' in str(e)


def test_bool_is_not_a_number(tmp_path):
    def m(d):
        d['cmd_cycle_ms'] = True
    e = _bad(tmp_path, m)
    assert e.key == 'cmd_cycle_ms'


def test_lower_above_upper(tmp_path):
    def m(d):
        d['joints'][0]['soft_limits'] = [100, -100]
    e = _bad(tmp_path, m)
    assert e.key == 'joints[0].soft_limits' and e.value == [100, -100]
    assert 'below upper' in str(e)


def test_soft_limit_outside_urdf(tmp_path):
    def m(d):
        d['joints'][4]['soft_limits'] = [-150, 120]
    e = _bad(tmp_path, m)
    assert e.key == 'joints[4].soft_limits' and 'URDF limits' in str(e)


def test_cartesian_limit_lower_above_upper(tmp_path):
    def m(d):
        d['cartesian']['soft_limits']['z'] = [500, 100]
    e = _bad(tmp_path, m)
    assert e.key == 'cartesian.soft_limits.z'


def test_unknown_key_names_valid_keys(tmp_path):
    def m(d):
        d['joints'][0]['max_sped'] = 3
    e = _bad(tmp_path, m)
    assert e.key == 'joints[0].max_sped' and 'max_speed' in str(e)


def test_wrong_unit(tmp_path):
    def m(d):
        d['joints'][0]['unit'] = 'rad'
    e = _bad(tmp_path, m)
    assert e.key == 'joints[0].unit' and 'deg' in str(e)


def test_joint_not_in_urdf(tmp_path):
    def m(d):
        d['joints'][3]['name'] = 'J9'
    e = _bad(tmp_path, m)
    assert e.key == 'joints[3].name' and 'J4' in str(e)


def test_axis_count_mismatch(tmp_path):
    e = _bad(tmp_path, lambda d: d['joints'].pop())
    assert e.key == 'joints'
    e = _bad(tmp_path, lambda d: d.update(axis_num=4))
    assert e.key == 'axis_num'


def test_home_outside_limits(tmp_path):
    def m(d):
        d['home'][4] = 150
    e = _bad(tmp_path, m)
    assert e.key == 'home[4]'


def test_kind_must_be_known(tmp_path):
    e = _bad(tmp_path, lambda d: d.update(kind='delta'))
    assert e.key == 'kind' and 'articulated' in str(e)


def test_gripper_joint_must_exist(tmp_path):
    def m(d):
        d['gripper']['joints'] = ['finger']
    e = _bad(tmp_path, m)
    assert e.key == 'gripper.joints[0]'


def test_frame_must_be_a_link(tmp_path):
    def m(d):
        d['frames']['flange_link'] = 'tool0'
    e = _bad(tmp_path, m)
    assert e.key == 'frames.flange_link' and 'flange' in str(e)


def test_missing_urdf_file(tmp_path):
    e = _bad(tmp_path, lambda d: d.update(urdf='nowhere.urdf'))
    assert e.key == 'urdf'
