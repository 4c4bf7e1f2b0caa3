"""A small least-recently-used cache: the set-up caches of models and systems (rules, forms, scatters, ...).

Their keys hold what the cached value depends on (arrays as their bytes),
and their values are read-only or copied on the way out: an entry is
shared by every model built from the same inputs.
"""
from __future__ import annotations

from collections import OrderedDict


class LRUCache:
    """At most ``size`` entries; the least recently used goes first (the set-up caches of the models).

    A key of None is never stored (the caller's way to say "do not cache").
    """

    def __init__(self, size: int):
        self.size = size
        self._entries: OrderedDict = OrderedDict()

    def get(self, key):
        """The entry of ``key`` (None if absent), marked as just used."""
        if key is None:
            return None
        value = self._entries.get(key)  # one comparison of the key (keys hold arrays' bytes)
        if value is not None:
            self._entries.move_to_end(key)
        return value

    def put(self, key, value):
        """Store ``value`` under ``key``; returns ``value``."""
        if key is not None:
            self._entries[key] = value
            while len(self._entries) > self.size:
                self._entries.popitem(last=False)
        return value

    def clear(self) -> None:
        self._entries.clear()

    def __len__(self) -> int:
        return len(self._entries)
