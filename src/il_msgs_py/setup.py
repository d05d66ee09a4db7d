from setuptools import find_packages, setup

package_name = 'il_msgs_py'

setup(
    name=package_name,
    version='0.1.0',
    packages=find_packages(exclude=['test']),
    package_data={package_name: ['fastdds_profile.xml']},
    data_files=[
        ('share/ament_index/resource_index/packages', ['resource/' + package_name]),
        ('share/' + package_name, ['package.xml', 'README.md']),
    ],
    install_requires=['setuptools'],
    zip_safe=True,
    maintainer='il team',
    maintainer_email='il@example.org',
    description='The il message contract: topic names, QoS and typed codecs onto common_interfaces.',
    license='Apache-2.0',
    entry_points={'console_scripts': ['node_host = il_msgs_py.host:main']},
)
