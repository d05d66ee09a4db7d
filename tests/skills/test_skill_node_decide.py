"""The skill node's choice of command, without DDS: SkillNode.decide run on a stand-in for the node's state."""
from types import SimpleNamespace

from il_msgs_py.messages import SkillRequest, Turn
from il_msgs_py.node_main import SayOnce
from il_msgs_py.rejections import Rejections
from il_skills.node import SkillNode
from il_skills.skills.base import GoTo
from il_skills.world_model import WorldModel


def test_requests_a_skill_cannot_serve_are_logged_once_by_kind_and_all_counted():
    """A stream of bad values (an individual-strategy node with a bug) is one line and a count, not one line
    and one remembered key per value."""
    logged = []
    node = SimpleNamespace(wm=WorldModel('left', 1), skills={'go_to': GoTo()}, say_once=SayOnce(logged.append),
                           rejections=Rejections(logged.append, inputs=('percept', 'skill')))
    for i in range(100):
        node.request = SkillRequest(cycle=node.wm.cycle, skill='go_to', args={'x': 1000.0 + i, 'y': 0.0})
        command, skill = SkillNode.decide(node)
        assert skill == 'hold' and isinstance(command.body, Turn)       # hold: no ball known, so search for it
    assert len(logged) == 1 and "cannot serve go_to {'x': 1000.0, 'y': 0.0}: argument 'x'" in logged[0]
    assert dict(node.rejections.counts) == {'skill:go_to:x': 100}
    # another kind of refusal is a line of its own
    node.request = SkillRequest(cycle=node.wm.cycle, skill='go_to', args={'x': 0.0, 'y': 'up'})
    assert SkillNode.decide(node)[1] == 'hold'
    assert len(logged) == 2 and "argument 'y'" in logged[1]
    assert dict(node.rejections.counts) == {'skill:go_to:x': 100, 'skill:go_to:y': 1}
