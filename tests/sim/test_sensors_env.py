"""Sensors (LiDAR, belief map) and the HexNav-v0 POMDP: properties, the env checker, determinism, pickling."""

from __future__ import annotations

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from hypothesis import given, settings
from hypothesis import strategies as st

from satplanner import ENV_ID
from satplanner.sim.env import HexNavEnv
from satplanner.sim.sensors import BLOCKED, DEFAULT_LIDAR_RANGE, FREE, UNKNOWN, BeliefMap, Lidar, Scan
from satplanner.world.hexgrid import LINE_NUDGE, axial_line, axial_to_offset, distance, neighbor, offset_to_axial
from satplanner.world.hexmap import HexMap

W, H = 17, 15


@st.composite
def worlds(draw: st.DrawFn) -> tuple[HexMap, tuple[int, int]]:
    """A random 17x15 map (density up to 35%) and a free robot cell."""
    seed = draw(st.integers(0, 2**32 - 1))
    density = draw(st.floats(0.0, 0.35))
    rng = np.random.default_rng(seed)
    grid = rng.random((H, W)) < density
    x, y = draw(st.integers(0, W - 1)), draw(st.integers(0, H - 1))
    grid[y, x] = False
    return HexMap(grid), (x, y)


@settings(max_examples=60, deadline=None)
@given(worlds(), st.integers(1, 7))
def test_lidar_sees_nothing_beyond_its_range_and_reports_true_states(world, rng: int) -> None:
    hexmap, origin = world
    scan = Lidar(rng).scan(hexmap, origin)
    for cell in scan.free + scan.blocked:
        assert distance(origin, cell) <= rng and hexmap.in_bounds(cell)
    assert all(hexmap.is_free(c) for c in scan.free)
    assert all(not hexmap.is_free(c) for c in scan.blocked)
    assert set(scan.free).isdisjoint(scan.blocked)


@settings(max_examples=60, deadline=None)
@given(worlds(), st.integers(1, 7))
def test_lidar_always_sees_its_neighbours_and_a_clear_line(world, rng: int) -> None:
    hexmap, origin = world
    scan = Lidar(rng).scan(hexmap, origin)
    seen = set(scan.free) | set(scan.blocked)
    for d in range(6):
        n = neighbor(origin, d)
        assert (n in seen) == hexmap.in_bounds(n)
    for cell in seen:  # nothing past the range, nothing off the map
        assert distance(origin, cell) <= rng and hexmap.in_bounds(cell)


@settings(max_examples=60, deadline=None)
@given(worlds(), st.integers(2, 7), st.data())
def test_lidar_occlusion_a_blocked_cell_hides_the_cells_behind_it_on_an_axis(world, rng: int, data) -> None:
    hexmap, origin = world
    d = data.draw(st.integers(0, 5))
    wall = neighbor(origin, d)
    if not hexmap.in_bounds(wall):
        return
    hexmap = hexmap.with_blocked([wall])
    behind = neighbor(wall, d)  # straight behind the wall along axis d: both nudged lines cross the wall
    scan = Lidar(rng).scan(hexmap, origin)
    assert wall in scan.blocked
    assert behind not in scan.free and behind not in scan.blocked


def test_lidar_on_an_empty_map_sees_the_whole_disc() -> None:
    hexmap = HexMap(np.zeros((H, W), dtype=bool))
    scan = Lidar(4).scan(hexmap, (8, 7))
    assert len(scan.free) == 3 * 4 * 5 + 1 and not scan.blocked


@settings(max_examples=60, deadline=None)
@given(worlds(), st.integers(1, 6), st.data())
def test_lidar_visibility_is_symmetric_between_free_cells(world, rng: int, data) -> None:
    hexmap, a = world
    scan_a = Lidar(rng).scan(hexmap, a)
    if not scan_a.free:
        return
    b = data.draw(st.sampled_from(sorted(scan_a.free)))
    assert a in Lidar(rng).scan(hexmap, b).free


def nudged_line(a, b, sign: int) -> list:
    """The hex line from ``a`` to ``b`` with the nudge or its negation (the two lines the LiDAR tries)."""
    nudge = (sign * LINE_NUDGE[0], sign * LINE_NUDGE[1])
    return [axial_to_offset(c) for c in axial_line(offset_to_axial(a), offset_to_axial(b), nudge)]


def test_lidar_visibility_matches_a_direct_line_check() -> None:
    """Oracle: a cell is seen iff one of the two nudged lines from the robot is clear strictly between."""
    rng = np.random.default_rng(3)
    hexmap = HexMap(rng.random((H, W)) < 0.25)
    origin = (8, 7)
    hexmap = hexmap.with_blocked([origin], value=False)
    scan = Lidar(5).scan(hexmap, origin)
    seen = set(scan.free) | set(scan.blocked)
    hidden = 0
    for y in range(H):
        for x in range(W):
            cell = (x, y)
            if distance(origin, cell) > 5:
                continue
            clear = [all(hexmap.is_free(c) for c in nudged_line(origin, cell, sign)[1:-1]) for sign in (1, -1)]
            assert (cell in seen) == (hexmap.in_bounds(cell) and any(clear)), cell  # seen iff a nudged line is clear
            hidden += not any(clear)
    assert hidden > 0  # the oracle also checked cells that must stay unseen


def test_belief_map_records_scans_and_reads_off_map_as_blocked() -> None:
    hexmap = HexMap(np.zeros((H, W), dtype=bool)).with_blocked([(5, 5)])
    belief = BeliefMap(W, H)
    assert belief.update(Lidar(2).scan(hexmap, (4, 5))) == 18  # the disc of 19 less (6, 5), hidden behind (5, 5)
    assert belief.get((6, 5)) == UNKNOWN
    assert belief.get((5, 5)) == BLOCKED and belief.get((4, 5)) == FREE and belief.get((12, 12)) == UNKNOWN
    assert belief.get((-1, 0)) == BLOCKED
    assert belief.update(Lidar(2).scan(hexmap, (4, 5))) == 0


# --- the environment -----------------------------------------------------------------------


def test_env_passes_the_gymnasium_checker() -> None:
    check_env(gym.make(ENV_ID).unwrapped)
    check_env(gym.make(ENV_ID, render_mode="rgb_array").unwrapped)


def test_seeded_reset_is_deterministic() -> None:
    def rollout(seed: int) -> list[tuple]:
        env = gym.make(ENV_ID)
        obs, info = env.reset(seed=seed)
        out = [(tuple(obs["position"]), info["goal"], obs["scan"].tobytes())]
        for a in [0, 1, 2, 3, 4, 5, 0, 0]:
            obs, reward, term, trunc, info = env.step(a)
            out.append((tuple(obs["position"]), reward, term, trunc, obs["scan"].tobytes()))
        return out

    assert rollout(7) == rollout(7)
    assert rollout(7) != rollout(8)


def test_env_refuses_moves_into_obstacles_and_off_the_map() -> None:
    hexmap = HexMap(np.zeros((5, 5), dtype=bool)).with_blocked([(1, 0)])
    env = HexNavEnv(hexmap, start=(0, 0), goal=(4, 4))
    env.reset(seed=0)
    _, _, _, _, info = env.step(0)  # E into the obstacle
    assert info["collision"] and env.position == (0, 0)
    _, _, _, _, info = env.step(3)  # W off the map
    assert info["collision"] and env.collisions == 2
    with pytest.raises(ValueError, match="invalid action"):
        env.step(6)


def test_env_ends_at_goal_on_budget_and_on_declaration() -> None:
    hexmap = HexMap(np.zeros((5, 5), dtype=bool))
    env = HexNavEnv(hexmap, start=(0, 0), goal=(1, 0), max_steps=1)
    env.reset(seed=0)
    assert env.step(0)[2] is True  # reached the goal: terminated
    env.reset(seed=0)
    _, _, term, trunc, _ = env.step(5)
    assert (term, trunc) == (False, True)
    env.reset(seed=0)
    _, _, term, _, info = env.declare_unreachable("walled in")
    assert term and info["declared_unreachable"] == "walled in"


def test_env_pickles_mid_episode() -> None:
    env = gym.make(ENV_ID)
    env.reset(seed=3)
    env.step(1)
    clone = pickle.loads(pickle.dumps(env))
    a = env.step(2)
    b = clone.step(2)
    assert np.array_equal(a[0]["scan"], b[0]["scan"]) and a[1:4] == b[1:4]


def test_the_per_slot_codes_are_rebuilt_exactly_from_a_scan_given_as_cell_lists() -> None:
    rng = np.random.default_rng(11)
    hexmap = HexMap(rng.random((H, W)) < 0.3)
    for radius, origin in ((3, (8, 7)), (5, (0, 0)), (2, (16, 14)), (4, (3, 8))):
        lidar = Lidar(radius)
        scan = lidar.scan(hexmap, origin)
        listed = Scan(origin, free=tuple(scan.free), blocked=tuple(scan.blocked))
        for built in (scan, listed):
            for got, want in zip(lidar.codes(built), lidar.cast(hexmap, origin), strict=True):
                assert np.array_equal(got, want) and got.dtype == want.dtype, (radius, origin)
        assert hash(listed) == hash(scan) and listed == scan


def test_a_cell_the_robot_bumped_into_stays_blocked_whatever_scans_say_later() -> None:
    world = HexMap(np.zeros((H, W), dtype=bool))
    belief = BeliefMap(W, H)
    belief.mark_blocked((5, 4))
    assert belief.bumped == {(5, 4)} and belief.get((5, 4)) == BLOCKED
    listed = Lidar(2).scan(world, (4, 4))
    assert belief.update(Scan(listed.origin, free=tuple(listed.free), blocked=())) == 18  # 19 seen, (5, 4) known
    assert belief.get((5, 4)) == BLOCKED and belief.get((3, 4)) == FREE
    blocked = belief.known_blocked()
    assert blocked.dtype == bool and blocked.shape == (H, W) and np.argwhere(blocked).tolist() == [[4, 5]]
    optimistic = belief.optimistic_map()
    assert optimistic.blocked.tolist() == blocked.tolist() and optimistic.is_free((0, 0))
    for off in ((-1, 3), (W, 3), (3, -1), (3, H)):
        assert belief.get(off) == BLOCKED
    assert belief.get((W - 1, H - 1)) == UNKNOWN and (belief.width, belief.height) == (W, H)


def test_the_belief_map_reads_the_cells_of_its_first_row_and_column_and_holds_one_byte_a_cell() -> None:
    belief = BeliefMap(W, H)
    assert belief.state.dtype == np.int8 and belief.state.nbytes == W * H  # a 1024² map's belief is 1 MiB
    world = HexMap(np.zeros((H, W), dtype=bool)).with_blocked([(0, 2)])
    belief.update(Lidar(2).scan(world, (0, 0)))
    assert [belief.get(c) for c in ((0, 0), (1, 0), (0, 1), (0, 2))] == [FREE, FREE, FREE, BLOCKED]


def test_a_scan_refuses_to_be_built_without_both_lists_or_both_slot_arrays() -> None:
    codes, slots = np.array([FREE], dtype=np.int8), (np.array([3]), np.array([4]))
    for partial in ({"free": ((3, 4),)}, {"blocked": ()}, {"codes": codes}, {"slots": slots},
                    {"free": ((3, 4),), "codes": codes}):  # fmt: skip
        with pytest.raises(ValueError, match=r"^a scan needs its free and blocked cells, or its codes and slots$"):
            Scan((3, 4), **partial)  # type: ignore[arg-type]
    assert Scan((3, 4), codes=codes, slots=slots).free == ((3, 4),)


def test_a_scan_with_lists_and_only_half_of_its_slot_form_is_learnt_from_its_lists() -> None:
    """A scan given as cell lists learns from them, whatever half of the per-slot form comes with it."""
    codes, slots = np.array([BLOCKED], dtype=np.int8), (np.array([5]), np.array([5]))
    for half in ({"codes": codes}, {"slots": slots}):
        belief = BeliefMap(W, H)
        assert belief.update(Scan((4, 5), free=((4, 5), (3, 5)), blocked=((5, 4),), **half)) == 3  # type: ignore[arg-type]
        assert [belief.get(c) for c in ((4, 5), (3, 5), (5, 4), (5, 5))] == [FREE, FREE, BLOCKED, UNKNOWN]


def test_distinct_scans_hash_apart_and_equal_ones_alike() -> None:
    hexmap = HexMap(np.random.default_rng(2).random((H, W)) < 0.3)
    lidar = Lidar(3)
    scans = {lidar.scan(hexmap, (x, y)) for x in range(W) for y in range(H) if hexmap.is_free((x, y))}
    assert len({hash(s) for s in scans}) == len(scans) == int((~hexmap.blocked).sum())


def test_the_lidar_s_default_range_and_its_refusal_of_a_range_below_one() -> None:
    assert Lidar().range == DEFAULT_LIDAR_RANGE == 6
    for bad in (0, -3):
        with pytest.raises(ValueError, match=r"^LiDAR range must be at least 1$"):
            Lidar(bad)


def test_a_longer_lidar_rebuilds_the_slots_of_a_shorter_one_s_scan() -> None:
    """Codes come back with the asking LiDAR's slots, even for a scan of another range (its disc is a subset)."""
    hexmap = HexMap(np.random.default_rng(4).random((H, W)) < 0.3)
    short, long = Lidar(2), Lidar(5)
    scan = short.scan(hexmap, (8, 7))
    xs, ys, codes = long.codes(scan)
    assert len(codes) == len(xs) == len(ys) == len(long.table.deltas) == 91
    seen = {(x, y): c for x, y, c in zip(xs.tolist(), ys.tolist(), codes.tolist(), strict=True) if c != UNKNOWN}
    assert seen == {**dict.fromkeys(scan.free, FREE), **dict.fromkeys(scan.blocked, BLOCKED)}
