"""Who captains each side of an `il match`: a learned captain plays from the view of the player its Q-table was
trained as (as `il eval team` plays it), every other captain as player 6."""
from il_cli.main import build_parser
from il_cli.match import Side, captain_unum, plan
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
    nodes = dict(plan(args, tmp_path / 'keys', 'id'))
    assert 'captain:=2' in nodes['/left/captain'] and 'captain:=6' in nodes['/right/captain']
    assert nodes['/left/p3/individual'] == ['my_node', 'left', '3', '2']       # the shipped table's player
    assert nodes['/right/p3/individual'] == ['my_node', 'right', '3', '6']     # the scripted captain's
