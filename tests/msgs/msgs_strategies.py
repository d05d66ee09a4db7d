"""Hypothesis strategies for valid il_msgs_py messages and for arbitrary JSON-shaped values."""
from hypothesis import HealthCheck, settings
from hypothesis import strategies as st

from il_msgs_py import messages as m
from il_msgs_py.contract import MAX_PLAYERS, PLAY_MODES, SIDES, VIEW_WIDTHS
from il_msgs_py.field import FLAG_NAMES, LINE_NAMES

FAST = settings(max_examples=200, deadline=None, database=None, suppress_health_check=[HealthCheck.too_slow])

nums = st.floats(-m.NUMBER_MAX, m.NUMBER_MAX)     # every finite number a message may carry
opt_nums = st.none() | nums
dists = st.floats(min_value=0.0, max_value=200.0)
cycles = st.integers(0, 10**6)
counters = st.integers(0, 10**9)
ints = st.integers(-m.INT_MAX, m.INT_MAX)
unums = st.integers(1, MAX_PLAYERS)
sides = st.sampled_from(SIDES)
views = st.sampled_from(VIEW_WIDTHS)
play_modes = st.sampled_from(PLAY_MODES)
names = st.text(st.characters(min_codepoint=32, max_codepoint=126), min_size=1, max_size=m.MAX_STR_CHARS)
says = st.text(st.characters(min_codepoint=32, max_codepoint=126, exclude_characters='"()'),
               min_size=1, max_size=m.SAY_MAX_CHARS)
tags = st.text('0123456789abcdef', min_size=1, max_size=m.TAG_MAX_CHARS)
small = dict(max_size=4)

body_commands = st.one_of(st.builds(m.Dash, nums, nums), st.builds(m.Turn, nums), st.builds(m.Kick, nums, nums),
                          st.builds(m.Catch, nums), st.builds(m.Move, nums, nums))
commands = st.builds(m.Command, cycles, st.none() | body_commands, opt_nums, st.none() | views,
                     st.none() | says, st.none() | tags)
body_senses = st.builds(m.BodySense, nums, nums, nums, nums, nums, nums, nums, views,
                        st.fixed_dictionaries({k: counters for k in m.COUNT_KEYS}))
seen_balls = st.builds(m.SeenBall, dists, nums, opt_nums, opt_nums, st.booleans())
seen_players = st.builds(m.SeenPlayer, dists, nums, st.none() | sides, st.none() | unums, opt_nums, opt_nums,
                         opt_nums, opt_nums, st.booleans())
visuals = st.builds(m.Visual, st.none() | seen_balls, st.lists(seen_players, **small).map(tuple),
                    st.lists(st.builds(m.SeenMarker, st.sampled_from(sorted(FLAG_NAMES)), dists, nums),
                             **small).map(tuple),
                    st.lists(st.builds(m.SeenMarker, st.sampled_from(sorted(LINE_NAMES)), dists, nums),
                             **small).map(tuple))
heards = st.builds(m.Heard, st.sampled_from(m.SENDERS), st.none() | unums, opt_nums, names)
percepts = st.builds(m.Percept, cycles, sides, unums, play_modes, body_senses, st.none() | visuals,
                     st.lists(heards, **small).map(tuple))
match_ids = st.from_regex(m.MATCH_ID, fullmatch=True)
game_states = st.builds(m.GameState, cycles, play_modes, counters, counters, st.integers(1, 4),
                        st.integers(0, MAX_PLAYERS), st.integers(0, MAX_PLAYERS), match_ids)
player_truths = st.builds(m.PlayerTruth, sides, unums, nums, nums, nums, nums, nums, nums, nums, nums, nums, views)
world_states = st.builds(m.WorldState, cycles, play_modes, counters, counters, st.builds(m.BallTruth, nums, nums,
                         nums, nums), st.lists(player_truths, **small).map(tuple), match_ids)
sim_stats = st.builds(m.SimStats, counters, counters, counters, counters,
                      st.dictionaries(names, counters, **small), counters, match_ids)
skill_requests = st.builds(m.SkillRequest, cycles, names,
                           st.dictionaries(names, nums | ints | names, **small), st.none() | says)
team_strategies = st.builds(m.TeamStrategy, cycles, sides, names, unums, cycles)

world_model_summaries = st.builds(m.WorldModelSummary, cycles, sides, unums, names,
                                  st.sampled_from(('none', *m.BODY_COMMANDS)), nums, nums, nums, nums,
                                  opt_nums, opt_nums, nums, counters, counters)

arg_maps = st.dictionaries(names, nums | ints | names, **small)
individual_decisions = st.builds(m.IndividualDecision, cycles, sides, unums, names, names, names, arg_maps,
                                 arg_maps, names)

captain_decisions = st.builds(m.CaptainDecision, cycles, sides, unums, names, counters, arg_maps,
                              st.dictionaries(names, nums, **small), names, nums)

MESSAGE_STRATEGIES = {m.Command: commands, m.Percept: percepts, m.GameState: game_states,
                      m.WorldState: world_states, m.SimStats: sim_stats, m.SkillRequest: skill_requests,
                      m.TeamStrategy: team_strategies, m.WorldModelSummary: world_model_summaries,
                      m.IndividualDecision: individual_decisions, m.CaptainDecision: captain_decisions}
any_message = st.one_of(*MESSAGE_STRATEGIES.values())

json_values = st.recursive(
    st.none() | st.booleans() | st.floats() | st.integers() | st.text(max_size=20),
    lambda inner: st.lists(inner, max_size=4) | st.dictionaries(st.text(max_size=10), inner, max_size=4),
    max_leaves=20)
