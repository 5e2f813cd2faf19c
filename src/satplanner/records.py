"""Frozen dataclasses built at the cost of plain ones: :func:`fast_init` for the records an agent makes every turn.

A ``@dataclass(frozen=True)`` sets each field in its generated ``__init__`` through
``object.__setattr__`` (Python 3.11), which costs about three times a plain assignment: a turn of the
SATPlanner agent builds a dozen such records (the turn's input, its window, the decision, the window
request, Self-Check's attempt, the Memory record, ...), so this was a tenth of a ``rule`` turn.
:func:`fast_init` replaces that ``__init__`` by one with the same signature that writes the new
instance's ``__dict__`` directly, then calls ``__post_init__`` as the dataclass would. The class is
unchanged otherwise (still frozen after construction, same equality, hash, repr, fields), and the
standard library has no option for it, hence these few lines of code generation, the technique
``dataclasses`` itself uses.

What it saves: with the dataclasses' own ``__init__`` a move of the default ``satplanner`` executes 13% more
instructions (0.659 M against 0.583 M, counted by callgrind over the 200 trials of
``benchmarks/agent_cost_breakdown.py --trials 200``, whose CPU time is too noisy on a shared machine for this).
"""

from __future__ import annotations

import dataclasses
from typing import Any, TypeVar

T = TypeVar("T")


class _Factory:
    """Default of a parameter whose field has a default factory (shown as ``dataclasses`` shows it)."""

    def __repr__(self) -> str:
        return "<factory>"


_FACTORY = _Factory()


def fast_init(cls: type[T]) -> type[T]:
    """Give the frozen dataclass ``cls`` an ``__init__`` that assigns its fields without ``object.__setattr__``.

    Supports positional and keyword fields with defaults and default factories and ``__post_init__``;
    raises ``TypeError`` on what it does not reproduce (a class that is not a frozen dataclass, slots,
    ``init=False`` or keyword-only fields, ``InitVar`` pseudo-fields).
    """
    params = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen or "__slots__" in cls.__dict__:
        raise TypeError(f"fast_init needs a frozen dataclass without slots, got {cls.__name__}")
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    if any(not f.init or f.kw_only for f in fields) or any(
        isinstance(t, dataclasses.InitVar) for t in cls.__annotations__.values()
    ):
        raise TypeError(f"fast_init does not support init=False, keyword-only or InitVar fields ({cls.__name__})")
    namespace: dict[str, Any] = {"_FACTORY": _FACTORY}
    own = "__dict_of_self"  # the instance's dict, under a name no field takes (a field ``d`` would shadow ``d``)
    signature, body = [], [f"    {own} = self.__dict__"]
    for f in fields:
        if f.default is not dataclasses.MISSING:
            namespace[f"_default_{f.name}"] = f.default
            signature.append(f"{f.name}=_default_{f.name}")
        elif f.default_factory is not dataclasses.MISSING:
            namespace[f"_factory_{f.name}"] = f.default_factory
            signature.append(f"{f.name}=_FACTORY")
            body.append(f"    if {f.name} is _FACTORY: {f.name} = _factory_{f.name}()")
        else:
            signature.append(f.name)
        body.append(f"    {own}[{f.name!r}] = {f.name}")
    if hasattr(cls, "__post_init__"):
        body.append("    self.__post_init__()")
    source = f"def __init__(self, {', '.join(signature)}):\n" + "\n".join(body)
    exec(source, namespace)
    init = namespace["__init__"]
    init.__qualname__ = f"{cls.__qualname__}.__init__"
    init.__doc__ = cls.__init__.__doc__
    init.__annotations__ = {**{f.name: f.type for f in fields}, "return": None}
    cls.__init__ = init  # type: ignore[method-assign]
    return cls
