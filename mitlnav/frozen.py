"""A read-only mapping for the frozen values passed between stages.

Responsibility: :class:`FrozenDict`, the mapping type of every dict-like field of a frozen value
(a world's regions and obstacles, a trajectory's events, a schedule's tables). Unlike
:class:`types.MappingProxyType` it owns a private copy of its items, compares equal to any mapping
with the same items (a plain ``dict`` included) and pickles, so frozen values can cross process
boundaries.

>>> m = FrozenDict({"A": 1})
>>> m["A"], m == {"A": 1}, list(m)
(1, True, ['A'])
>>> m["B"] = 2
Traceback (most recent call last):
TypeError: 'FrozenDict' object does not support item assignment
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping
from typing import Any, TypeVar

__all__ = ["FrozenDict"]

K = TypeVar("K")
V = TypeVar("V")


class FrozenDict(Mapping[K, V]):
    """An immutable mapping: a private ``dict`` copy behind the read-only :class:`Mapping` interface."""

    __slots__ = ("_items",)
    _items: dict[K, V]

    def __init__(self, items: Mapping[K, V] | Iterable[tuple[K, V]] = ()) -> None:
        object.__setattr__(self, "_items", dict(items))

    def __getitem__(self, key: K) -> V:
        return self._items[key]

    def __iter__(self) -> Iterator[K]:
        return iter(self._items)

    def __len__(self) -> int:
        return len(self._items)

    def __contains__(self, key: object) -> bool:
        return key in self._items

    def __repr__(self) -> str:
        return f"FrozenDict({self._items!r})"

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"'FrozenDict' object attribute {name!r} is read-only")

    def __reduce__(self) -> tuple[type[FrozenDict[K, V]], tuple[dict[K, V]]]:
        return (FrozenDict, (self._items,))
