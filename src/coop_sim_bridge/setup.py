from setuptools import find_packages, setup

package_name = 'coop_sim_bridge'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='coop maintainers',
    maintainer_email='maintainers@coop-robotics.org',
    description='MuJoCo bridge node standing in for the Franka Panda FCI (1 kHz) and ESTUN EtherCAT drives (5 ms) of a cooperative manipulation cell.',
    license='BSD-3-Clause',
    entry_points={
        'console_scripts': [
            'bridge_node = coop_sim_bridge.bridge_node:main',
        ],
    },
)
