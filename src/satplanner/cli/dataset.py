"""``satplanner dataset``: the paper's evaluation set, seeded start-goal pairs on a given map, or the structured set.

The generator is imported inside the command: ``satplanner dataset --help`` pays only for typer.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

STRUCTURED_DEFAULTS = {"maps": 6, "pairs": 5, "seed": 4000}
"""``--structured``'s defaults: maps of every kind, pairs per map, and the held-out set's seed
(:data:`satplanner.world.problemsets.STRUCTURED_SEED`, written out: importing it would import numpy for ``--help``)."""


def dataset(
    out: Annotated[Path, typer.Option(help="Output directory for the .map and .scen files.")],
    maps: Annotated[
        int | None,
        typer.Option(
            min=1, show_default=False, help="Number of random maps (default 100; with --structured: 6 of every kind)."
        ),
    ] = None,
    pairs: Annotated[
        int | None,
        typer.Option(min=1, show_default=False, help="Start-goal pairs per map (default 10; with --structured: 5)."),
    ] = None,
    seed: Annotated[
        int | None,
        typer.Option(
            show_default=False,
            help="Random seed, default 0 (with --structured: 4000); same seed and arguments: byte-identical files.",
        ),
    ] = None,
    generator: Annotated[
        list[str] | None,
        typer.Option("--generator", "-g", help="Generator setting KEY=VALUE (repeatable), e.g. width=22 walls=3."),
    ] = None,
    for_map: Annotated[
        Path | None,
        typer.Option("--for-map", metavar="MAP", help="Instead: PAIRS seeded start-goal pairs on this .map file."),
    ] = None,
    force: Annotated[
        bool, typer.Option("--force", help="With --for-map: overwrite an existing MAP.scen (and map copy) in OUT.")
    ] = False,
    structured: Annotated[
        bool,
        typer.Option(
            "--structured",
            help="Instead: the held-out structured set (mazes, rooms, spirals, U-traps, combs, city blocks).",
        ),
    ] = False,
) -> None:
    """Write the paper's evaluation set: MAPS random maps x PAIRS start-goal pairs (.map + .scen).

    With --for-map MAP: PAIRS start-goal pairs on MAP instead (drawn like the dataset's; -g min_distance=N applies),
    written to OUT/<MAP name>.scen; an existing one is refused unless --force.

    With --structured: the held-out maps unlike the generated ones instead, MAPS of every kind with PAIRS pairs
    each, drawn from their own seed (not the benchmark's seed 0, which is refused).
    """
    from satplanner.errors import InputError
    from satplanner.world.dataset import dataset_hash, generator_config, write_dataset, write_pairs_for_map

    if structured:
        if for_map is not None or generator:
            raise InputError("--structured draws its own maps: it takes neither --for-map nor -g/--generator")
        from satplanner.world.structured import KINDS, write_structured

        maps = STRUCTURED_DEFAULTS["maps"] if maps is None else maps
        pairs = STRUCTURED_DEFAULTS["pairs"] if pairs is None else pairs
        try:
            scens = write_structured(out, STRUCTURED_DEFAULTS["seed"] if seed is None else seed, maps, pairs)
        except ValueError as exc:
            raise InputError(str(exc)) from None
        typer.echo(
            f"wrote {len(scens)} maps ({', '.join(KINDS)}) and {len(scens) * pairs} trials to {out} "
            f"(dataset sha256 {dataset_hash(scens)[:16]})"
        )
        return
    maps, pairs, seed = 100 if maps is None else maps, 10 if pairs is None else pairs, 0 if seed is None else seed
    cfg = generator_config(generator or [])
    if for_map is not None:
        scen = write_pairs_for_map(for_map, out, pairs, seed, cfg, force)
        n = len(scen.read_text(encoding="utf-8").splitlines()) - 1
        typer.echo(f"wrote {n} trials on {for_map.name} to {scen} (dataset sha256 {dataset_hash([scen])[:16]})")
        return
    scens = write_dataset(out, maps, pairs, seed, cfg)
    typer.echo(f"wrote {maps} maps and {maps * pairs} trials to {out} (dataset sha256 {dataset_hash(scens)[:16]})")
