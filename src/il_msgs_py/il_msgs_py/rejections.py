"""Decoding on the receiving side: a malformed message is counted by reason and logged once, never raised."""
from __future__ import annotations

from collections import Counter
from typing import Callable

from .messages import ContractError


class Rejections:
    """Counts the messages a node took, by topic, and those it refused, by 'topic:field' (logging the first of
    each reason). `inputs`: the topics the node reads; they are counted from 0, so that the summary shows an
    input that never arrived (a publisher that never linked, a third-party node publishing elsewhere).
    Reasons name fields, and a sender can make up any number of unknown keys: past MAX_REASONS distinct
    reasons, further new ones are counted as 'topic:other', so that the counts stay small."""

    MAX_REASONS = 64

    def __init__(self, log: Callable[[str], None], inputs: tuple[str, ...] = ()):
        self.counts: Counter = Counter()
        self.accepted: Counter = Counter({topic: 0 for topic in inputs})
        self.log = log

    def decode(self, cls, msg, topic: str):
        """cls.decode(msg), or None (counted, and logged the first time for its reason)."""
        try:
            value = cls.decode(msg)
        except ContractError as e:
            self.reject(topic, e.field, str(e))
            return None
        self.accepted[topic] += 1
        return value

    def own_percept(self, msg, side: str, unum: int):
        """The Percept in msg if it is well formed and for this player (side, unum), else None (counted)."""
        from .messages import Percept
        percept = self.decode(Percept, msg, 'percept')
        if percept is not None and (percept.side, percept.unum) != (side, unum):
            self.reject('percept', 'another_player', f'a percept for {percept.side} {percept.unum}')
            return None
        return percept

    def reject(self, topic: str, reason: str, detail: str = '') -> None:
        key = f'{topic}:{reason}'
        if key not in self.counts and len(self.counts) >= self.MAX_REASONS:
            key = f'{topic}:other'
        self.counts[key] += 1
        if self.counts[key] == 1:
            self.log(f'ignoring a message on {topic} ({detail or reason}); further ones are counted')

    def summary(self) -> str:
        return (f'accepted {dict(self.accepted)}; rejected {sum(self.counts.values())} by reason '
                f'{dict(self.counts)}')
