"""``laminate emulate``: a virtual Arduino running StandardFirmata on a pseudo-terminal, the
design's simulated plant behind it in real time (:mod:`kinematics.bench.emulator`)."""

from __future__ import annotations

from pathlib import Path

import typer

from laminate.app.cli.app import app


@app.command()
def emulate(
    design_file: Path = typer.Argument(..., metavar="DESIGN", help="design YAML file with a hardware: section"),
    plant: Path | None = typer.Option(None, "--plant", metavar="PLANT.yaml",
                                         help="the truth to simulate where it differs from the design "
                                              "(identified keys per joint, pump:, sensors:)"),
    seed: int = typer.Option(0, "--seed", help="noise seed"),
    state: Path | None = typer.Option(None, "--state", metavar="FILE",
                                         help="keep the last value and voltage of every pump pin in this JSON file"),
    silent_after: float | None = typer.Option(None, "--silent-after", metavar="S",
                                                 help="stop sending S seconds after each connection (a board gone silent), "
                                                      "for tests of the host"),
    realtime: bool = typer.Option(False, "--realtime",
                                  help="run at real-time priority (SCHED_RR; needs root or CAP_SYS_NICE), "
                                       "as a board has its own CPU"),
) -> None:
    """Emulate the design's bench: prints 'port: /dev/pts/N' first, then runs until stopped (Ctrl-C)."""
    import sys

    import numpy as np

    from laminate.app.cli.common import design_errors, fail
    from laminate.design.spec import load_design

    with design_errors():
        design = load_design(design_file)
        from kinematics.bench.emulator import Emulator
        from kinematics.bench.model import bench_model
        from kinematics.bench.plant_file import PlantFile, load_plant
        from kinematics.bench.virtual_plant import VirtualPlant, truth_of

        model = bench_model(design)
        truth_file = load_plant(plant, list(model.names)) if plant is not None else PlantFile()
        truth = truth_of(model, truth_file)
    if silent_after is not None and not silent_after >= 0:
        raise fail(f"--silent-after must be a number of seconds >= 0, got {silent_after:g}")
    hw = model.hardware
    # compile the plant's kernels before the board is announced, not during its first second
    warm = VirtualPlant(truth, model.conditioning, np.random.default_rng(0))
    warm.step(np.zeros((len(model.names), 2)))
    warm.read_adc(model.conditioning.joints[0].angle[0])
    rng = np.random.default_rng(seed)
    board = Emulator(hw.pins, VirtualPlant(truth, model.conditioning, rng), model.conditioning, hw.baud, hw.supply_v,
                     state, silent_after, say=lambda text: print(text, file=sys.stderr, flush=True))
    if realtime:
        from kinematics.bench.realtime import request_realtime

        warning = request_realtime()
        if warning:
            print(f"emulator: {warning}", file=sys.stderr, flush=True)
    print(f"port: {board.port}", flush=True)
    board.run()
