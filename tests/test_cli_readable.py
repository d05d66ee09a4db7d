"""`il eval <policy>` without --json: the result as indented lines a person reads."""
from il_cli.train import readable


def test_an_evaluation_reads_as_indented_lines_with_intervals_and_long_lists_summed_up():
    result = {'learned': {'distance_gained': {'mean': 14.08, 'interval': [13.633, 14.527]}, 'pass_rate': 0.292},
              'captains': {'random': {'goal_difference': 0.02,
                                      'per_match_goal_difference': [1, -2, 0, 3, 0, 0, 1, 2, -1]}},
              'relabel': {}, 'flags': [True, False], 'seed': 1}
    assert readable(result) == [
        'learned:',
        '  distance_gained: 14.08 [13.633, 14.527]',
        '  pass_rate: 0.292',
        'captains:',
        '  random:',
        '    goal_difference: 0.02',
        '    per_match_goal_difference: 9 values from -2 to 3',
        'relabel: {}',
        'flags: [True, False]',
        'seed: 1',
    ]
