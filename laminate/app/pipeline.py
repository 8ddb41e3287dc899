"""What ``laminate build`` writes, as an ordered list of named steps over one build context.

App layer: with the command line, the only code that ties the design core to ``export`` and
``kinematics`` (the import contracts in ``pyproject.toml`` say so). A :class:`BuildContext`
holds what several steps share and makes each piece once, when a step first asks for it: the
design rules' results (the command line's check and the preview's DRC layer), each link's solids
(the chain's inertias and the meshes), the robot chain (URDF, viewer, workspace) and the link
meshes (URDF, viewer). Each step is a function
``(context, folder) -> None`` that writes its own files into ``folder`` (a temporary folder the
command line moves into place when every step has succeeded); the steps are independent and
deterministic and run one after another, and the manifest is written last, over everything they
wrote. The design rules may be running meanwhile on another thread (GEOS releases the GIL, the
files are mostly Python): the context then waits for them only where a step reads them.
"""

from __future__ import annotations

from collections.abc import Callable
from concurrent.futures import Future
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

from laminate.layout.coupon import Coupon, build_coupon
from laminate.layout.layers.paths import Laminate
from laminate.rules import RuleResult, run_rules

if TYPE_CHECKING:  # the robot model is imported only by the steps that need it
    from kinematics.robot.chain import Chain
    from kinematics.robot.inertia import Solid
    from kinematics.robot.meshes import LinkMesh


class BuildContext:
    """One design's laminate and what the build's steps share, each made once on first use."""

    def __init__(self, laminate: Laminate, rules: Future[tuple[RuleResult, ...]] | None = None) -> None:
        """``rules``: the design rules already running (on another thread), if so."""
        self.laminate = laminate
        self._rules = rules

    @cached_property
    def rule_results(self) -> tuple[RuleResult, ...]:
        """Every design rule's result (:func:`laminate.rules.run_rules`)."""
        return self._rules.result() if self._rules is not None else run_rules(self.laminate)

    @cached_property
    def coupon(self) -> Coupon:
        """The test coupon, test joint included (:func:`laminate.layout.coupon.build_coupon`): one
        layout of its own, shared by the cut files, the settings and the fabrication sheet."""
        return build_coupon(self.laminate.design)

    @cached_property
    def solids(self) -> dict[str, tuple[Solid, ...]]:
        """Every link's prisms of material (:func:`kinematics.robot.inertia.link_solids`)."""
        from kinematics.robot.inertia import link_solids

        return link_solids(self.laminate)

    @cached_property
    def chain(self) -> Chain:
        """The Pinocchio chain (:func:`kinematics.robot.chain.build_chain`)."""
        from kinematics.robot.chain import build_chain

        return build_chain(self.laminate, self.solids)

    @cached_property
    def meshes(self) -> dict[str, tuple[LinkMesh, ...]]:
        """Every link's meshes with the pouch lenses (:func:`kinematics.robot.meshes.link_meshes`);
        shared by the steps, so read them and do not modify them."""
        from kinematics.robot.meshes import link_meshes

        return link_meshes(self.laminate, self.chain, solids=self.solids)


Step = Callable[[BuildContext, Path], None]


def _cut_files(ctx: BuildContext, folder: Path) -> None:
    from export.dxf import write_cut_files

    write_cut_files(ctx.laminate, folder, ctx.coupon)


def _laser_settings(ctx: BuildContext, folder: Path) -> None:
    from export.settings import write_settings

    write_settings(ctx.laminate, folder, ctx.coupon)


def _previews(ctx: BuildContext, folder: Path) -> None:
    from export.preview import write_previews

    write_previews(ctx.laminate, folder, ctx.rule_results)


def _fabrication_sheet(ctx: BuildContext, folder: Path) -> None:
    from export.fabrication import write_fabrication_sheet

    write_fabrication_sheet(ctx.laminate, folder, ctx.coupon)


def _robot_model(ctx: BuildContext, folder: Path) -> None:
    from kinematics.robot.mjcf import write_mjcf
    from kinematics.robot.urdf import write_robot
    from kinematics.sim.robot_dynamics import robot_dynamics

    dynamics = robot_dynamics(ctx.laminate, ctx.chain)  # the simulator's joints, for both files
    write_robot(ctx.laminate, folder, ctx.chain, ctx.meshes, dynamics)
    write_mjcf(ctx.laminate, folder, ctx.chain, ctx.meshes, dynamics)


def _viewer(ctx: BuildContext, folder: Path) -> None:
    from kinematics.view.viewer import write_viewer_html

    write_viewer_html(ctx.laminate, folder, ctx.chain, ctx.meshes)


def _workspace(ctx: BuildContext, folder: Path) -> None:
    from kinematics.view.workspace_plot import write_workspace_png

    write_workspace_png(ctx.laminate, folder, ctx.chain)


def _joint_torques(ctx: BuildContext, folder: Path) -> None:
    from export.joints_plot import write_joints_plot
    from laminate.pneumatics.pumps import sustained_pressures_kpa

    write_joints_plot(ctx.laminate, folder, sustained_pressures_kpa(ctx.laminate.design))


def build_steps() -> list[tuple[str, Step]]:
    """The build's steps in order. Each imports its writer when it runs, so ``laminate check``
    and the other commands stay light."""
    # the previews, the one step that needs the design rules, come last: a build that runs the
    # rules on another thread (``laminate build``) writes every other file meanwhile
    return [
        ("cut files", _cut_files),
        ("laser settings", _laser_settings),
        ("fabrication sheet", _fabrication_sheet),
        ("robot model", _robot_model),
        ("viewer", _viewer),
        ("workspace", _workspace),
        ("joint torques", _joint_torques),
        ("previews", _previews),
    ]


def write_outputs(context: BuildContext, folder: Path, on_step: Callable[[str], None] | None = None) -> None:
    """Run every build step into ``folder``, then write the manifest over what they wrote."""
    from export.manifest import write_manifest

    for label, step in build_steps():
        if on_step is not None:
            on_step(label)
        step(context, folder)
    if on_step is not None:
        on_step("manifest")
    write_manifest(context.laminate, folder)
