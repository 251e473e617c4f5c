from setuptools import find_packages, setup

package_name = 'coop_admittance'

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
    description='Decentralized admittance control',
    license='BSD-3-Clause',
    entry_points={
        'console_scripts': [
            'robot_node = coop_admittance.robot_node:main',
        ],
    },
)
