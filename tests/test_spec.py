"""The planner-spec grammar: one parser for every command, canonical text that round-trips, typed options."""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from satplanner.bench.specs import PlannerSpec, parse_spec_list, resolve
from satplanner.errors import InputError
from satplanner.planners import make_planner
from satplanner.spec import MAX_NESTING, Spec, format_spec, parse_assignments, parse_spec, parse_specs


def test_a_list_of_specs_with_nested_reasoner_options() -> None:
    specs = parse_specs(["astar, rrtstar:iterations=100,first_solution=true", "satplanner:reasoner=llm(model=o1,x=1)"])
    assert specs == [
        Spec("astar"),
        Spec("rrtstar", (("iterations", "100"), ("first_solution", "true"))),
        Spec("satplanner", (("reasoner", Spec("llm", (("model", "o1"), ("x", "1")))),)),
    ]


def test_quoted_values_keep_commas_parentheses_and_colons() -> None:
    spec = parse_spec("""satplanner:reasoner=llm(base_url=http://127.0.0.1:8080/v1,llm_cache="a,b (1).sqlite")""")
    inner = dict(spec.options)["reasoner"]
    assert dict(inner.options) == {"base_url": "http://127.0.0.1:8080/v1", "llm_cache": "a,b (1).sqlite"}
    assert parse_spec(format_spec(spec)) == spec


_text = st.text(st.characters(codec="utf-8", exclude_categories=("Cs",)), max_size=12)
_key = st.from_regex(r"[a-z][a-z0-9_]{0,6}", fullmatch=True)
_name = st.from_regex(r"[a-z][a-z0-9_.\-]{0,8}", fullmatch=True)
_values = st.one_of(
    _text.map(str.strip),
    st.builds(
        lambda n, o: Spec(n, tuple(o.items())),
        _name,
        st.dictionaries(_key, _text.map(str.strip), min_size=1, max_size=3),
    ),
)


@given(_name, st.dictionaries(_key, _values, max_size=4))
def test_format_then_parse_is_the_identity(name: str, options: dict) -> None:
    """For text values and nested specs with options (a bare nested name reads back as text, typed by its field)."""
    spec = Spec(name, tuple(options.items()))
    assert parse_spec(format_spec(spec)) == spec


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("astar:", "expected KEY=VALUE"),
        ("astar:iterations", "expected '=' after 'iterations'"),
        ("satplanner:reasoner=llm(model=o1", "expected ')' to close llm("),
        ("astar:x=1,x=2", "option 'x' given twice"),
        ("astar:x=f(1", "expected '=' after '1'"),
        ('astar:x="open', 'unclosed "'),
        ("astar:x=a)b", "unexpected ')'"),
        ("astar dijkstra", "unexpected 'd'"),
    ],
)
def test_malformed_specs_name_the_problem_and_where(text: str, words: str) -> None:
    with pytest.raises(InputError, match="bad planner spec") as caught:
        parse_specs(text)
    assert words in str(caught.value)


def test_specs_nest_up_to_the_limit_and_no_deeper() -> None:
    def nested(depth: int) -> str:
        return "satplanner:reasoner=" + "r(a=" * depth + "x" + ")" * depth

    deepest = parse_spec(nested(MAX_NESTING))
    assert format_spec(deepest) == nested(MAX_NESTING)
    with pytest.raises(InputError, match=f"specs nested more than {MAX_NESTING} deep"):
        parse_spec(nested(MAX_NESTING + 1))
    siblings = parse_spec(nested(MAX_NESTING) + ",other=" + nested(MAX_NESTING).split("=", 1)[1])
    assert len(siblings.options) == 2  # the depth is of one value's nesting, not of all the values before it


def test_the_canonical_label_keeps_only_non_defaults_in_field_order() -> None:
    spec = PlannerSpec.parse("satplanner:reasoner=llm(timeout=30,model=o1),memory=false,max_steps=0,aow=yes")
    assert spec.label == "satplanner:memory=false,reasoner=llm(model=o1,timeout=30.0)"
    assert PlannerSpec.parse(spec.label) == spec
    assert PlannerSpec.parse("satplanner:reasoner=rule").label == "satplanner"


def test_every_spelling_of_one_configuration_has_one_key() -> None:
    a = resolve(PlannerSpec.parse("satplanner:reasoner=llm(timeout=30,model=o1),memory=no"))
    b = resolve(PlannerSpec.of("satplanner", memory=False, reasoner=Spec("llm", (("model", "o1"), ("timeout", 30)))))
    assert a.config_hash == b.config_hash and a.spec == b.spec


def test_results_stored_before_the_grammar_keep_their_keys() -> None:
    """Hashes of the configurations as the previous releases stored them (Table I reruns from a stored database)."""
    stored = {
        "astar": "4cf584f1c46df432",
        "rrtstar": "f16c22a862840913",
        "rrtstar:iterations=100": "9a5f816b5dd87046",
        "dstar-lite:lidar_range=3": "48415c9e4e871ac1",
        # SATPlanner's configuration gained the look budget (lookahead, on by default): its decisions changed,
        # so its results stored before must not be reused, and its keys are new.
        "satplanner": "55a2525a5b0fe59c",
        "satplanner:memory=false": "207b24a0a2b18b2d",
        "satplanner:self_check=false": "3f50701e9b84b27f",
        "satplanner:reasoner=llm(model=o1,llm_cache=o1.sqlite)": "e69356a0ce818ea8",
        "satplanner:reasoner=hybrid(model=x,llm_cache=h.sqlite)": "35a0056f45a179dd",
        "satplanner:reasoner=replay(llm_cache=c.sqlite,of=hybrid)": "f277c967b02d46c2",
        "satplanner:aow=false": "f12e74e7fd6789e3",
        # The rule reasoner's look and prices were the planner's options when these were stored
        # (satplanner:lookahead=10,wall_cost=2,wall_reach=4 and so on): the same keys under the new spelling.
        "satplanner:reasoner=rule(lookahead=10,wall_cost=2,wall_reach=4)": "e906b24e059f4cd1",
        "satplanner:reasoner=rule(unseen_cost=1.5,look_past_unseen=true)": "ae6b184c1840c3ba",
        "satplanner:reasoner=rule(lookahead=0)": "ab54c6ebe76c1758",
        "satplanner:reasoner=rule(lookahead=0),memory=false": "24caba0235a8e327",
        "satplanner:reasoner=rule(wall_cost=3,unseen_cost=2)": "2f300a8a027c5571",
    }
    assert {text: resolve(PlannerSpec.parse(text)).config_hash for text in stored} == stored
    # Options added later that keep the decisions at their default are keyed only when set.
    priced = resolve(PlannerSpec.parse("satplanner:reasoner=rule(unseen_cost=1.5)"))
    assert priced.config_hash != stored["satplanner"] and priced.config["unseen_cost"] == 1.5
    assert "unseen_cost" not in resolve(PlannerSpec.parse("satplanner:reasoner=rule(unseen_cost=1)")).config


def test_the_rule_options_moved_onto_the_reasoner_are_refused_in_their_old_place_with_the_new_spelling() -> None:
    with pytest.raises(InputError, match=r"write reasoner=rule\(lookahead=10,wall_cost=2\)"):
        PlannerSpec.parse("satplanner:lookahead=10,wall_cost=2")
    with pytest.raises(InputError, match="reasoner 'llm' has no option 'wall_cost'"):
        PlannerSpec.parse("satplanner:reasoner=llm(model=x,wall_cost=3)")


def test_a_list_on_the_command_line_is_split_by_the_same_parser() -> None:
    labels = [s.label for s in parse_spec_list(["astar,satplanner:memory=false,dijkstra", "astar"])]
    assert labels == ["astar", "satplanner:memory=false", "dijkstra"]


@pytest.mark.parametrize(
    ("text", "words"),
    [
        ("satplanner:step_budget=8", "option 'step_budget' is now called 'max_steps': write max_steps=8"),
        (
            "satplanner:reasoner=hybrid,reasoner_options=model=o1;llm_cache=c",
            "write reasoner=hybrid(model=o1,llm_cache=c)",
        ),
        ("satplanner:reasoner=llm(model=o1,colour=blue)", "reasoner 'llm' has no option 'colour'"),
        ("satplanner:reasoner=gpt", "unknown reasoner 'gpt'"),
        ("satplanner:memory=maybe", "planner 'satplanner' option 'memory' expects bool, got 'maybe'"),
        ("satplanner:lidar_range=0", "planner 'satplanner' option 'lidar_range' must be >= 1, got 0"),
        ("satplanner:max_steps=-1", "planner 'satplanner' option 'max_steps' must be >= 0, got -1"),
        ("astar:memory=false", "planner 'astar' has no option 'memory'; known: none"),
        ("satplanner:reasoner=llm(model=o1,fallback=maybe)", "option 'fallback' must be one of none, rule, got maybe"),
        ("satplanner:reasoner=llm(model=o1,family=gpt)", "reasoner 'llm' option 'family' must be one of auto, chat,"),
        (
            "dstar-lite:first_direction=6",
            "planner 'dstar-lite' option 'first_direction' must be between 0 and 5, got 6",
        ),
        ("rrtstar:max_time_s=nan", "planner 'rrtstar' option 'max_time_s' must be > 0, got nan"),
    ],
)
def test_bad_options_name_the_option_as_written(text: str, words: str) -> None:
    with pytest.raises(InputError) as caught:
        make_planner(text)
    assert words in str(caught.value)


def test_python_takes_the_same_spec_text_or_typed_values() -> None:
    assert make_planner("rrtstar:iterations=100").options.iterations == 100  # type: ignore[attr-defined]
    typed = make_planner("satplanner", max_steps=8, reasoner="rule")
    assert typed.config() == make_planner("satplanner:max_steps=8").config()
    with pytest.raises(InputError, match="given both in the spec"):
        make_planner("rrtstar:iterations=100", iterations=200)
    with pytest.raises(InputError, match=r"expects int, got 1\.5"):
        make_planner("rrtstar", iterations=1.5)


def test_key_value_settings_use_the_option_rule() -> None:
    assert parse_assignments(["width=22", "wall-length=4-9", 'name="a,b"']) == {
        "width": "22",
        "wall_length": "4-9",
        "name": "a,b",
    }
    with pytest.raises(InputError, match="bad generator setting 'width'"):
        parse_assignments(["width"], "generator setting")


def test_a_reasoner_is_written_the_same_way_alone_as_inside_a_planner_spec() -> None:
    from satplanner.bench.ablation import ablation_of, ablation_specs

    specs = ablation_specs("llm(model=o1)")  # bench --table2 --reasoner 'llm(model=o1)'
    assert [s.label for s in specs][:2] == [
        "satplanner:reasoner=llm(model=o1)",
        "satplanner:memory=false,reasoner=llm(model=o1)",
    ]
    assert [ablation_of(s) for s in specs] == ["full", "no-memory", "no-aow", "no-self-check"]
    with pytest.raises(InputError, match="bad reasoner spec 'a b': expected NAME or NAME"):
        make_planner("satplanner", reasoner="a b")


def test_a_declared_range_is_checked_the_same_way_in_python_as_in_a_spec() -> None:
    """One check (``spec.check_ranges``) on both paths: ``Options(...)`` in Python refuses what the spec refuses."""
    from satplanner.agent.agent import AgentConfig
    from satplanner.llm.options import LLMReasonerOptions
    from satplanner.planners.dstar_lite import DStarLiteOptions
    from satplanner.robot.controller import ControllerOptions

    with pytest.raises(InputError, match=r"^option 'lidar_range' must be >= 1, got 0$"):
        AgentConfig(lidar_range=0)
    with pytest.raises(InputError, match=r"^planner 'satplanner' option 'lidar_range' must be >= 1, got 0$"):
        make_planner("satplanner:lidar_range=0")
    with pytest.raises(InputError, match="option 'family' must be one of auto, chat"):
        LLMReasonerOptions(family="gpt")
    with pytest.raises(InputError, match=r"option 'first_direction' expects int, got 1\.5"):
        DStarLiteOptions(first_direction=1.5)  # type: ignore[arg-type]
    with pytest.raises(InputError, match="option 'depth' must be between 1 and 8, got 9"):
        ControllerOptions(depth=9)


def test_every_planner_declares_its_ranges_beside_its_options_and_checks_them_however_built() -> None:
    """No hand-written range loop left: an Options class with a declared range derives from ``Checked``."""
    import dataclasses

    from satplanner.agent.agent import AgentConfig
    from satplanner.llm.options import LLMReasonerOptions
    from satplanner.planners import planner_names
    from satplanner.planners.registry import planner_class
    from satplanner.spec import Checked

    classes = {planner_class(name).Options for name in planner_names()} | {AgentConfig, LLMReasonerOptions}
    ranged = {
        c for c in classes if any({"min", "max", "above", "choices"} & f.metadata.keys() for f in dataclasses.fields(c))
    }
    assert {"SATPlannerOptions", "DStarLiteOptions", "RRTstarOptions", "DWAOptions", "LLMReasonerOptions"} <= {
        c.__name__ for c in ranged
    }
    assert all(issubclass(c, Checked) for c in ranged), [c for c in ranged if not issubclass(c, Checked)]


def test_the_llm_options_know_every_model_family_of_the_client() -> None:
    from satplanner.llm.client import FAMILIES
    from satplanner.llm.options import FAMILY_NAMES

    assert tuple(FAMILIES) == FAMILY_NAMES
