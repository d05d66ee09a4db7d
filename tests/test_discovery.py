"""DDS discovery on one host with as many participants as a full match, under ROS_AUTOMATIC_DISCOVERY_RANGE
=LOCALHOST and the project's Fast DDS profile (which every test process inherits from conftest)."""
import json
import os
import subprocess
import sys
from pathlib import Path

MATCH_PARTICIPANTS = 2 * (2 * 11) + 2 + 1 + 1      # players' two nodes, captains, the sim, il match


def discovered_counts(n: int, domain: int) -> list[int]:
    script = Path(__file__).with_name('many_participants.py')
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    out = subprocess.run([sys.executable, str(script), str(n), '20'], env=env, capture_output=True, text=True,
                         timeout=120, check=True)
    return json.loads(out.stdout.splitlines()[-1])


def test_every_participant_of_a_full_match_discovers_every_other(ros_domain):
    """rmw_fastrtps announces to participant ids 0..31 only, under LOCALHOST: without the profile's wider
    range, participants 32 and above never discover each other (each of them saw 33 of 40)."""
    n = MATCH_PARTICIPANTS
    assert n > 32
    seen = discovered_counts(n, ros_domain)
    assert seen == [n] * n, f'participants that missed others: {[(i, s) for i, s in enumerate(seen) if s != n]}'
