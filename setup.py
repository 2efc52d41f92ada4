# Copyright 2026 snake_robot contributors
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

from glob import glob
import os
import subprocess

from setuptools import find_packages
from setuptools import setup
from setuptools.command.sdist import sdist

package_name = 'snake_robot'


def data_files_under(folder):
    """Install every file below folder under share/snake_robot/folder, keeping the tree."""
    out = []
    for root, _dirs, files in os.walk(folder):
        paths = [os.path.join(root, f) for f in files if not f.endswith('.pyc')]
        if paths:
            out.append((os.path.join('share', package_name, root), paths))
    return out


class SdistWithRevision(sdist):
    """An sdist that records the git revision it was made from, in snake_common/REVISION."""

    def make_release_tree(self, base_dir, files):
        super().make_release_tree(base_dir, files)
        try:
            rev = subprocess.run(['git', 'rev-parse', 'HEAD'], capture_output=True, text=True,
                                 timeout=10, check=True).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            return
        with open(os.path.join(base_dir, 'snake_common', 'REVISION'), 'w') as f:
            f.write(rev + '\n')


setup(
    name=package_name,
    cmdclass={'sdist': SdistWithRevision},
    package_data={'snake_common': ['REVISION']},
    version='0.1.0',
    packages=find_packages(exclude=['test', 'test.*', 'bench']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
        ('share/' + package_name + '/launch', glob('launch/*.launch.py')),
    ] + data_files_under('config') + data_files_under('rviz'),
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='snake_robot maintainers',
    maintainer_email='maintainers@users.noreply.snakerobot.example',
    description='Serpenoid gaits with head correction, PyBullet simulation and servo driver '
                'for snake robots.',
    license='Apache-2.0',
    extras_require={'test': ['pytest', 'hypothesis']},
    entry_points={
        'console_scripts': [
            'gait_node = snake_gait.gait_node:main',
            'teleop_node = snake_gait.teleop_node:main',
            'sim_node = snake_sim.sim_node:main',
            'target_node = snake_seek.target_node:main',
            'seek_node = snake_seek.seek_node:main',
            'driver_node = snake_driver.driver_node:main',
            'snake-gait-demo = snake_gait.demo:main',
            'snake-sim = snake_sim.cli.sim:main',
            'snake-tune = snake_sim.cli.tune:main',
            'snake-replay = snake_sim.cli.replay:main',
            'snake-urdf = snake_description.cli:main',
            'snake-results = snake_sim.cli.results:main',
            'snake-servo = snake_driver.cli:main',
            'snake-seek-pick = snake_seek.pick:main',
        ],
    },
)
