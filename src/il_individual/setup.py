from setuptools import find_packages, setup

package_name = 'il_individual'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['formations/*.json', 'weights/*.npz', 'weights/*.json', 'weights/*.png']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
    ],
    install_requires=['setuptools'],
    zip_safe=False,
    maintainer='il team',
    maintainer_email='il@example.org',
    description='il individual strategy: formations, the dribble-or-pass choice, the individual-strategy node.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['individual = il_individual.node:main']},
)
