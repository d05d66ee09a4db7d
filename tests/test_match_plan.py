"""What `il match` plans to start. Who captains each side: a learned captain plays from the view of the player its
Q-table was trained as (as `il eval team` plays it), every other captain as player 6. The match id it gives
the simulator."""
import secrets
import subprocess

from il_cli.main import build_parser
from il_cli.match import Side, captain_unum, new_match_id, plan
from il_cli.processes import python_node
from il_skills import nets
from il_team.node import WEIGHTS_DIR


def _table_trained_as(folder, unum):
    shipped = nets.QTable.load(WEIGHTS_DIR / 'captain.npz', 'captain')
    nets.QTable(shipped.q, shipped.visits, dict(shipped.meta, captain=unum)).save(folder / 'captain.npz')


def test_a_learned_captain_is_the_player_its_table_was_trained_as_where_the_team_has_it(tmp_path):
    _table_trained_as(tmp_path, 4)
    learned = Side('left', 'learned', 'learned', 'learned', [], weights=str(tmp_path))
    assert [captain_unum(learned, n) for n in (11, 5, 4, 3)] == [4, 4, 4, 3]     # 3 players: the last one
    shipped = nets.QTable.load(WEIGHTS_DIR / 'captain.npz', 'captain').meta['captain']
    assert captain_unum(Side('left', 'learned', 'learned', 'learned', []), 11) == shipped == 2
    for other in ('scripted', 'random', 'fixed:offensive', 'cmd:my_captain {captain}', 'none'):
        assert [captain_unum(Side('right', 'learned', 'scripted', other, []), n) for n in (11, 5)] == [6, 5]


def test_each_sides_captain_node_and_captain_placeholder_get_its_own_unum(tmp_path):
    external = 'cmd:my_node {side} {unum} {captain}'
    args = build_parser().parse_args(['match', '--players', '11', '--left-individual', external,
                                      '--right-individual', external])
    nodes = {p.name: p.argv for p in plan(args, tmp_path / 'keys', 'id')}
    assert 'captain:=2' in nodes['/left/captain'] and 'captain:=6' in nodes['/right/captain']
    assert nodes['/left/p3/individual'] == ['my_node', 'left', '3', '2']       # the shipped table's player
    assert nodes['/right/p3/individual'] == ['my_node', 'right', '3', '6']     # the scripted captain's


def test_a_match_id_reaches_the_simulator_as_a_string_whatever_its_random_digits(monkeypatch):
    """The simulator is started with -p match_id:=ID. Hex digits that are all digits (CI drew '7342838833909268')
    read as an integer there, and the simulator refused to start; the id il match makes now starts with a
    letter. A bad half_time makes the simulator stop at its own check, after the parameters' types."""
    def sim_says(match_id):
        argv = python_node('il_sim.node', 'sim', '', {'players_left': 1, 'players_right': 0, 'half_time': 0,
                                                      'match_id': match_id})
        out = subprocess.run(argv, capture_output=True, text=True, timeout=60)
        assert out.returncode == 2, out.stderr
        return out.stderr
    monkeypatch.setattr(secrets, 'token_hex', lambda n: '7342838833909268')
    assert "match_id' to '7342838833909268' of type 'INTEGER'" in sim_says(secrets.token_hex(8))
    said = sim_says(new_match_id())
    assert 'half_time must be at least 1' in said and 'match_id' not in said, said


def test_group_puts_a_players_or_a_sides_built_in_nodes_in_one_host_process_and_leaves_external_ones_alone(tmp_path):
    def processes(*flags):
        args = build_parser().parse_args(['match', '--players', '2', '--left-host', 'ip netns exec a', *flags])
        return {p.name: p for p in plan(args, tmp_path / 'keys', 'id')}
    node = processes()
    assert all(p.nodes == (name,) for name, p in node.items()) and len(node) == 11
    assert node['/left/p1/skills'].argv[:5] == ['ip', 'netns', 'exec', 'a', node['/sim'].argv[0]]
    player = processes('--group', 'player', '--right-individual', 'cmd:mine {unum}')
    assert sorted(player) == ['/left/captain', '/left/p1', '/left/p2', '/right/captain', '/right/p1/individual',
                              '/right/p1/skills', '/right/p2/individual', '/right/p2/skills', '/sim']
    assert player['/left/p2'].nodes == ('/left/p2/skills', '/left/p2/individual')
    assert player['/right/p1/individual'].argv == ['mine', '1']      # external: a process of its own, as it was
    host = player['/left/p2'].argv
    assert host[:4] == ['ip', 'netns', 'exec', 'a'] and host[5:7] == ['-m', 'il_msgs_py.host']
    # each node's own arguments, as its own process would have them, between its MODULE:CLASS and `--`
    skills = host.index('il_skills.node:SkillNode')
    assert host[skills + 1:host.index('--', skills)] == node['/left/p2/skills'].argv[7:]
    individual = host.index('il_individual.node:IndividualNode')
    assert host[individual + 1:host.index('--', individual)] == node['/left/p2/individual'].argv[7:]
    side = processes('--group', 'side')
    assert sorted(side) == ['/left', '/right', '/sim'] and len(side['/left'].nodes) == 5
    assert side['/left'].nodes[-1] == '/left/captain' and side['/right'].argv[:2] == [node['/sim'].argv[0], '-m']
