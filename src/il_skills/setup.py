from setuptools import find_packages, setup

package_name = 'il_skills'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    # the shipped trained policies: numpy arrays, their metrics and learning curves
    package_data={package_name: ['weights/*.npz', 'weights/*.json', 'weights/*.png']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='il team',
    maintainer_email='il@example.org',
    description='il basic skills: the player world model, learned and analytic skills, the skill node.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['skills = il_skills.node:main', 'chase = il_skills.chase:main']},
)
