"""One ament_python package, swingfree_ros, installing swingfree_core and swingfree_ros."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = 'swingfree_ros'

setup(
    name=PACKAGE,
    version='0.4.0',
    packages=find_packages(include=['swingfree_core', 'swingfree_core.*', 'swingfree_ros',
                                    'swingfree_ros.*']),
    data_files=[
        ('share/ament_index/resource_index/packages', [f'resource/{PACKAGE}']),
        (f'share/{PACKAGE}', ['package.xml']),
        (f'share/{PACKAGE}/params', glob('params/*.yaml')),
        (f'share/{PACKAGE}/launch', glob('launch/*.py')),
        (f'share/{PACKAGE}/foxglove', glob('foxglove/*.json')),
    ],
    # The runtime section of requirements.txt (which pins the versions), less the ROS packages
    # that a ROS install provides; test/test_install_metadata.py keeps the two in step.
    install_requires=['setuptools', 'numpy', 'scipy', 'pyyaml', 'mcap', 'mcap-ros2-support',
                      'lz4', 'zstandard', 'matplotlib', 'tqdm', 'mujoco', 'numba',
                      'clarabel', 'threadpoolctl'],
    zip_safe=True,
    maintainer='swingfree maintainers',
    maintainer_email='maintainers@swingfree.invalid',
    description='Swing-free trajectories for UAVs with a suspended load (learned planner).',
    license='Apache-2.0',
    python_requires='>=3.10',
    entry_points={
        'console_scripts': [
            'swingfree = swingfree_core.cli:main',
            'planner_node = swingfree_ros.planner_node:main',
            'sim_vehicle = swingfree_ros.sim_vehicle:main',
            'mission = swingfree_ros.mission:main',
            'px4_bridge = swingfree_ros.px4_bridge:main',
            'crazyflie_bridge = swingfree_ros.crazyflie_bridge:main',
        ],
    },
)
