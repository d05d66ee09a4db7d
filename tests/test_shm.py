"""The test session's clean-up of Fast DDS shared-memory files left by processes that died."""
import fcntl
import os
import time

from shm import remove_unused


def make(directory, name, age_s):
    path = directory / name
    path.write_bytes(b'')
    t = time.time() - age_s
    os.utime(path, (t, t))
    return path


def test_only_old_unlocked_files_made_during_the_session_go(tmp_path):
    start = time.time() - 3600
    seg = 'fastrtps_0123456789abcdef'
    for name in (seg, seg + '_el'):                                     # a dead process's segment
        make(tmp_path, name, 120)
    for name in ('fastrtps_port7411', 'fastrtps_port7411_el', 'sem.fastrtps_port7411_mutex'):
        make(tmp_path, name, 120)                                     # a dead listener's port
    live = make(tmp_path, 'fastrtps_00000000000000aa_el', 120)       # a live process holds its lock
    make(tmp_path, 'fastrtps_00000000000000aa', 120)
    make(tmp_path, 'fastrtps_00000000000000bb_el', 1)                 # just made: maybe not locked yet
    make(tmp_path, 'fastrtps_00000000000000cc_el', 7200)              # from before the session
    make(tmp_path, 'fastrtps_port7412', 120)                          # no lock file: not judged
    make(tmp_path, 'other_el', 120)
    with open(live, 'ab') as held:
        fcntl.flock(held, fcntl.LOCK_EX | fcntl.LOCK_NB)
        removed = remove_unused(tmp_path, since=start)
    assert removed == ['fastrtps_0123456789abcdef_el', 'fastrtps_port7411_el']
    assert sorted(os.listdir(tmp_path)) == ['fastrtps_00000000000000aa', 'fastrtps_00000000000000aa_el',
                                            'fastrtps_00000000000000bb_el', 'fastrtps_00000000000000cc_el',
                                            'fastrtps_port7412', 'other_el']
