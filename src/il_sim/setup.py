from setuptools import find_packages, setup

package_name = 'il_sim'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='il team',
    maintainer_email='il@example.org',
    description='The il soccer simulator node: a RoboCup-style 2D field simulation publishing world state '
                'and markers over ROS 2.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['sim = il_sim.node:main']},
)
