"""fast_init: a frozen dataclass built by direct ``__dict__`` writes behaves as the dataclass's own ``__init__``."""

from __future__ import annotations

import dataclasses
import inspect
from dataclasses import dataclass, field

import pytest
from hypothesis import given
from hypothesis import strategies as st

from satplanner.agent.memory import LocalMemoryEntry, MemoryView, RetrievedMemory, TurnRecord
from satplanner.agent.reasoner import Decision, ObstacleClaim, TurnInput
from satplanner.agent.selfcheck import Attempt, CheckedDecision
from satplanner.agent.window import ObservationWindow, WindowRequest
from satplanner.records import fast_init
from satplanner.sim.executor import MoveReport


def _sample(fast: bool) -> type:
    @dataclass(frozen=True)
    class Sample:
        a: int
        b: str = "x"
        c: list[int] = field(default_factory=list)
        d: tuple[int, ...] = ()

        def __post_init__(self) -> None:
            if self.a < 0:
                raise ValueError("a must be >= 0")

    return fast_init(Sample) if fast else Sample


PLAIN, FAST = _sample(False), _sample(True)


@given(st.integers(0, 10**6), st.text(max_size=5), st.lists(st.integers(), max_size=3), st.booleans())
def test_the_same_objects_as_the_dataclass_init(a: int, b: str, c: list[int], by_keyword: bool) -> None:
    args = {"a": a, "b": b, "c": c} if by_keyword else None
    plain = PLAIN(**args) if args else PLAIN(a, b, c)
    fast = FAST(**args) if args else FAST(a, b, c)
    assert dataclasses.asdict(plain) == dataclasses.asdict(fast)
    assert repr(plain).split("(", 1)[1] == repr(fast).split("(", 1)[1]
    assert fast == FAST(a, b, list(c)) and fast != FAST(a + 1, b, c)


def test_defaults_factories_post_init_and_frozenness() -> None:
    one, two = FAST(1), FAST(2)
    assert (one.b, one.c, one.d) == ("x", [], ())
    assert one.c is not two.c  # a factory per instance
    with pytest.raises(ValueError, match="a must be >= 0"):
        FAST(-1)
    with pytest.raises(dataclasses.FrozenInstanceError):
        one.a = 3  # type: ignore[misc]
    with pytest.raises(TypeError):
        FAST()  # type: ignore[call-arg]
    assert str(inspect.signature(FAST.__init__)) == str(inspect.signature(PLAIN.__init__))


@pytest.mark.parametrize(
    "cls",
    [
        *(LocalMemoryEntry, MemoryView, RetrievedMemory, TurnRecord, Decision, ObstacleClaim, TurnInput),
        *(Attempt, CheckedDecision, ObservationWindow, WindowRequest, MoveReport),
    ],
)
def test_the_agent_records_keep_their_fields_as_parameters(cls: type) -> None:
    params = inspect.signature(cls).parameters
    assert list(params) == [f.name for f in dataclasses.fields(cls)]
    for f in dataclasses.fields(cls):
        if f.default is not dataclasses.MISSING:
            assert params[f.name].default == f.default


def test_refuses_what_it_does_not_reproduce() -> None:
    @dataclass
    class Mutable:
        a: int

    @dataclass(frozen=True)
    class KeywordOnly:
        a: int = field(kw_only=True)

    @dataclass(frozen=True, slots=True)
    class Slotted:
        a: int

    for cls in (Mutable, KeywordOnly, Slotted):
        with pytest.raises(TypeError, match="fast_init"):
            fast_init(cls)
