"""``satplanner dataset``: the paper's evaluation set, or seeded start-goal pairs on a given map.

The generator is imported inside the command: ``satplanner dataset --help`` pays only for typer.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer


def dataset(
    out: Annotated[Path, typer.Option(help="Output directory for the .map and .scen files.")],
    maps: Annotated[int, typer.Option(min=1, help="Number of random maps.")] = 100,
    pairs: Annotated[int, typer.Option(min=1, help="Start-goal pairs per map.")] = 10,
    seed: Annotated[int, typer.Option(help="Random seed (same seed and arguments: byte-identical files).")] = 0,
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
) -> None:
    """Write the paper's evaluation set: MAPS random maps x PAIRS start-goal pairs (.map + .scen).

    With --for-map MAP: PAIRS start-goal pairs on MAP instead (drawn like the dataset's; -g min_distance=N applies),
    written to OUT/<MAP name>.scen; an existing one is refused unless --force.
    """
    from satplanner.world.dataset import dataset_hash, generator_config, write_dataset, write_pairs_for_map

    cfg = generator_config(generator or [])
    if for_map is not None:
        scen = write_pairs_for_map(for_map, out, pairs, seed, cfg, force)
        n = len(scen.read_text(encoding="utf-8").splitlines()) - 1
        typer.echo(f"wrote {n} trials on {for_map.name} to {scen} (dataset sha256 {dataset_hash([scen])[:16]})")
        return
    scens = write_dataset(out, maps, pairs, seed, cfg)
    typer.echo(f"wrote {maps} maps and {maps * pairs} trials to {out} (dataset sha256 {dataset_hash(scens)[:16]})")
