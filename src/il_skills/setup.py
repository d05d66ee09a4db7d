from setuptools import find_packages, setup

package_name = 'il_skills'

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
    description='il player skills: ROS 2 nodes that turn simulator observations into player commands, starting with a ball chaser.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['chase = il_skills.chase:main']},
)
