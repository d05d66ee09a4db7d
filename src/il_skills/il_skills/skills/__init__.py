"""The basic skills: each maps a world model (plus the request's arguments) to one body command a cycle.

A skill is an object with `name` and `act(wm, args) -> Command`, built once per player by its
`load(weights_dir)` factory (learned skills read their weights then, and fail with WeightsError if they
cannot). `registry(weights_dir)` builds them all; the skill node and the trainers use the same objects.
"""
