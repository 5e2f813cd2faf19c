"""The compiled D* Lite's own machinery: searches that share a thread's work arrays do not disturb one another."""

from __future__ import annotations

from satplanner.planners.dstar_lite import DStarLite
from satplanner.planners.dstar_lite_reference import ReferenceDStarLite
from satplanner.world.hardmaps import far_gap_wall


def test_two_live_searches_on_one_map_size_keep_their_own_state() -> None:
    mp = far_gap_wall()
    w, h = mp.hexmap.width, mp.hexmap.height
    wall = [y * w + x for y in range(h) for x in range(w) if mp.hexmap.blocked[y, x]]
    searches = [cls(w, h, mp.start, mp.goal) for cls in (DStarLite, DStarLite, ReferenceDStarLite)]
    searches[0].block(wall)  # the first knows the wall, the others do not
    for s in searches:
        s.compute_shortest_path()
    assert searches[0].planned_path() != searches[1].planned_path() == searches[2].planned_path()
    assert searches[1].expansions == searches[2].expansions and searches[1].pushes == searches[2].pushes
    searches[2].block(wall)
    searches[2].compute_shortest_path()
    fresh = DStarLite(w, h, mp.start, mp.goal)  # lent a new work area while the others are alive
    fresh.block(wall)
    fresh.compute_shortest_path()
    assert searches[0].planned_path() == searches[2].planned_path() == fresh.planned_path()
    assert searches[0].rhs[searches[0].start] == searches[2].rhs[searches[2].start]
