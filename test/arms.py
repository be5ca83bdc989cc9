"""Third-party robot descriptions shipped in PyPI packages, as a user would point the node at
them: pybullet_data's UFACTORY xArm6 and KUKA LBR iiwa, example-robot-data's UR5."""

from __future__ import annotations

import pathlib

import pybullet_data

SITE = pathlib.Path(pybullet_data.getDataPath()).parent
URDFS = {
    'xarm6': SITE / 'pybullet_data' / 'xarm' / 'xarm6_robot.urdf',
    'iiwa': SITE / 'pybullet_data' / 'kuka_iiwa' / 'model.urdf',
    'ur5': (SITE / 'cmeel.prefix' / 'share' / 'example-robot-data' / 'robots' / 'ur_description'
            / 'urdf' / 'ur5_robot.urdf'),
}
#: SRDFs shipped with a description (MoveIt's disabled self-collision pairs)
SRDFS = {'ur5': URDFS['ur5'].parents[1] / 'srdf' / 'ur5.srdf'}
#: the chain of each: (base link, tip link)
CHAINS = {'xarm6': ('link_base', 'link6'), 'iiwa': ('lbr_iiwa_link_0', 'lbr_iiwa_link_7'),
          'ur5': ('base_link', 'tool0')}
ARMS = tuple(URDFS)


def minimal_yaml(arm: str, folder: pathlib.Path, extra: str = '') -> pathlib.Path:
    """The two required lines (URDF and chain), plus ``extra`` lines."""
    base, tip = CHAINS[arm]
    path = folder / f'{arm}.yaml'
    path.write_text(f'urdf: {URDFS[arm]}\nframes: {{base_link: {base}, flange_link: {tip}}}\n'
                    + extra)
    return path


def generated_yaml(arm: str, folder: pathlib.Path) -> pathlib.Path:
    """What ``actctl robot-config`` writes for the arm (the home searched, the SRDF named
    where the description ships one), in ``folder``."""
    from act_interface.tools.robot_config import robot_config_text

    base, tip = CHAINS[arm]
    path = folder / f'{arm}_generated.yaml'
    if not path.is_file():
        srdf = SRDFS.get(arm)
        path.write_text(robot_config_text(str(URDFS[arm]), base, tip,
                                          srdf=str(srdf) if srdf else None))
    return path
