"""ament_python package act_interface."""

import glob

from setuptools import find_packages, setup

package_name = 'act_interface'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(include=[package_name, f'{package_name}.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{package_name}']),
        (f'share/{package_name}', ['package.xml']),
        (f'share/{package_name}/config', sorted(glob.glob('config/*.yaml'))),
        (f'share/{package_name}/config/urdf', sorted(glob.glob('config/urdf/*.urdf'))),
        (f'share/{package_name}/config/params', sorted(glob.glob('config/params/*.yaml'))),
        (f'share/{package_name}/launch', sorted(glob.glob('launch/*.launch.py'))),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='act_interface developers',
    maintainer_email='dev@act-interface.invalid',
    description='ACT interface (JARA_ARM) node for robot arms on ROS 2 Jazzy',
    license='Apache-2.0',
    tests_require=['pytest'],
    entry_points={
        'console_scripts': [
            'act_node = act_interface.ros.main:main',
            'actctl = act_interface.tools.cli:main',
        ],
    },
)
