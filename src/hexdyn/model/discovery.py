"""Leg discovery: the serial chains of one-DoF joints from the trunk to a foot.

Legs are found from the URDF tree, not from names. Every leaf link is a candidate foot; its
chain of moving joints up to the trunk must have at least one joint and only one-DoF joints
(revolute, continuous, prismatic). Real URDFs have leaves that are not feet (motor rotors,
shoulder covers, sensors), so candidates are then pruned:

1. a leaf whose chain is a strict prefix of another leaf's chain is a part of that leg (a rotor
   on the thigh), not a foot;
2. leaves with the same chain (the foot and, say, a sensor on the shank) are one leg: the foot
   is the one named like a foot (``foot``, ``toe``, ``contact``, ``sole``, ``paw``), else
   the farthest from the hip at the neutral pose;
3. chains that share their first joint but branch later are one leg: the deepest chain wins
   (then the name, then the distance);
4. where at least two of the remaining feet are named like feet, chains whose leaf is not (an
   arm, an antenna) are not legs;
5. a chain whose foot cannot reach the ground is not a leg (a pan-tilt head, a humanoid's
   arms): the lowest point of its foot over a sampling of its joint ranges stays more than
   :data:`GROUND_TOLERANCE` of the legs' depth (hip to lowest point) above the ground, the
   lowest point that at least two chains reach.

A leaf whose origin is its joint's axis (the leg ends at its knee) gets its foot point from its
geometry (:mod:`hexdyn.model.foot_inference`), added to the model as an operational frame; so
does a leaf not named like a foot whose body's geometry reaches :data:`BEYOND_FRAME` times
farther from the last joint than the leaf's origin (an adapter fixed below the knee with the
foot sphere at the shank's tip: the origin is an attachment, not the contact point).

Each leaf not taken as a foot is reported with the reason (:attr:`hexdyn.Robot.discovery_notes`),
each chain that is not a leg too (:attr:`hexdyn.Robot.left_out`), and both in the error message
when no leg is found. A leg map (:mod:`hexdyn.model.legmap`) replaces all this:
it names the feet and orders the legs. Without one, legs are ordered front to rear (hip x
descending), left before right (hip y descending): the paper's numbering for the hexapod and FL,
FR, HL, HR for a quadruped.

Discovery takes time linear in the number of links: the chain facts (depth, first joint, a
joint of the wrong kind) are computed once per joint, rule 1 marks each joint once, and only
the chosen legs' joint lists are built.
"""

from __future__ import annotations

import difflib
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from hexdyn.errors import ModelError, item_list
from hexdyn.model.foot_inference import add_foot_frame, foot_frame_name, infer_foot
from hexdyn.model.inertias import body_links
from hexdyn.model.legmap import LegMap, LegSpec
from hexdyn.model.robot import Leg
from hexdyn.model.scratch import pinocchio_data
from hexdyn.model.urdf_tree import UrdfTree

#: Link names that look like feet.
FOOT_NAME = re.compile(r"foot|toe|contact|sole|paw", re.IGNORECASE)
_SEPARATORS = "_-. "


#: Chains of at most this many joints are listed in full in the notes.
_NOTE_JOINTS = 6
#: A foot frame this close to its joint's axis is that axis, not a contact point, m.
_AT_JOINT_M = 1e-9
#: Joint values per joint of the grid that samples a chain's workspace (chains of up to
#: _GRID_JOINTS joints; longer ones get _RANDOM_SAMPLES random configurations).
_GRID_VALUES = 5
_GRID_JOINTS = 3
_RANDOM_SAMPLES = 256
#: A chain reaches the ground when its lowest point is within this fraction of the legs' depth
#: (hip to lowest point) of the ground (the lowest point at least two chains reach).
GROUND_TOLERANCE = 0.25
#: A leaf link not named like a foot whose body's geometry gives a foot point this many times
#: farther from the last joint than the link's origin takes that point: the link's origin is
#: then an attachment (an adapter, a shank cover), not the contact point.
BEYOND_FRAME = 1.5


@dataclass
class _Chain:
    """A candidate leg: the moving joints from the trunk to ``last``, which moves the foot."""

    foot: str
    frame_id: int
    last: int
    depth: int
    first: int
    reach_m: float = 0.0
    footlike: bool = False
    #: the foot point in the last joint's frame (None: the frame's origin) and its source
    point_joint_m: np.ndarray | None = None
    source: str = ""
    #: why no foot point was found (the leg then needs a leg map's foot_offset)
    no_foot: str | None = None


def _common_prefix(names: list[str]) -> str:
    """The common prefix of names, cut back to a separator (``FL_HAA, FL_HFE`` -> ``FL``)."""
    if not names:
        return ""
    prefix = names[0]
    for name in names[1:]:
        while not name.startswith(prefix):
            prefix = prefix[:-1]
    if len(names) > 1 and prefix and prefix[-1] not in _SEPARATORS:
        complete = all(len(n) == len(prefix) or n[len(prefix)] in _SEPARATORS for n in names)
        if not complete:
            cut = max(prefix.rfind(s) for s in _SEPARATORS)
            prefix = prefix[: cut + 1] if cut >= 0 else ""
    return prefix.rstrip(_SEPARATORS)


def _root_joint(model: pin.Model) -> int:
    return 1 if model.njoints > 1 and model.names[1] == "root_joint" else 0


def _frame_ids(model: pin.Model) -> dict[str, int]:
    """Frame index by name, a link (body) frame first where names repeat (one pass)."""
    body: dict[str, int] = {}
    other: dict[str, int] = {}
    for index, frame in enumerate(model.frames):
        (body if frame.type == pin.FrameType.BODY else other).setdefault(frame.name, index)
    return {**other, **body}


class _JointFacts:
    """Per joint, in one pass (a parent's index is below its children's): the chain's facts.

    Attributes:
        root: the root joint (1 with a free flyer, else 0, the universe).
        depth: number of moving joints from the trunk to the joint, itself included.
        first: the first moving joint of that chain.
        bad: why that chain is not a leg (a joint that is not one-DoF), or None.
    """

    def __init__(self, model: pin.Model) -> None:
        self.root = _root_joint(model)
        self.parents = [int(p) for p in model.parents]
        n = model.njoints
        self.depth = [0] * n
        self.first = list(range(n))
        self.bad: list[str | None] = [None] * n
        for joint in range(self.root + 1, n):
            parent = self.parents[joint]
            nv = int(model.nvs[joint])
            own = f"joint {model.names[joint]!r} has {nv} DoF, not 1" if nv != 1 else None
            if parent > self.root:
                self.depth[joint] = self.depth[parent] + 1
                self.first[joint] = self.first[parent]
                self.bad[joint] = self.bad[parent] or own
            else:
                self.depth[joint] = 1
                self.bad[joint] = own

    def joints_to(self, last: int) -> list[int]:
        """The moving joints from the trunk to ``last``, trunk first."""
        chain = []
        joint = last
        while joint > self.root:
            chain.append(joint)
            joint = self.parents[joint]
        chain.reverse()
        return chain


class _Discovery:
    """The state of one discovery: the model at its neutral pose and the notes so far."""

    def __init__(self, model: pin.Model, tree: UrdfTree) -> None:
        self.model = model
        self.tree = tree
        trunk = tree.root
        self.q0 = pin.neutral(model)
        self._place_neutral()
        self.frame_ids = _frame_ids(model)
        self.facts = _JointFacts(model)
        trunk_id = self.frame_ids.get(trunk)
        if trunk_id is None:  # pragma: no cover - the root link is always a frame
            raise ModelError(f"{tree.path.name}: the trunk link {trunk!r} is not a frame")
        self.trunk_id = trunk_id
        self.oMtrunk = self.oMf[trunk_id]
        self.bodies = body_links(model)

    def _place_neutral(self) -> None:
        """The joints' and frames' world placements at the neutral pose (copies), oMi and oMf."""
        data = pinocchio_data(self.model)
        pin.framesForwardKinematics(self.model, data, self.q0)
        self.oMi = [placement.copy() for placement in data.oMi]
        self.oMf = [placement.copy() for placement in data.oMf]

    def refresh(self) -> None:
        """Recompute the neutral pose's placements after frames were added."""
        self._place_neutral()
        self.frame_ids = _frame_ids(self.model)

    def hip_body(self, chain: _Chain) -> pin.SE3:
        """The placement of a chain's first joint in the trunk frame, at the neutral pose."""
        return self.oMtrunk.actInv(self.oMi[chain.first])

    def reach(self, chain: _Chain) -> float:
        foot = self.oMf[chain.frame_id].translation
        hip = self.oMi[chain.first].translation
        return float(np.linalg.norm(foot - hip))

    def chain_to(self, foot: str, frame_id: int) -> tuple[_Chain | None, str | None]:
        """The candidate leg to a frame, or None and why it is not a leg."""
        last = int(self.model.frames[frame_id].parentJoint)
        if last <= self.facts.root:
            return None, "rigidly attached to the trunk (no moving joint)"
        if self.facts.bad[last] is not None:
            return None, self.facts.bad[last]
        chain = _Chain(
            foot=foot,
            frame_id=frame_id,
            last=last,
            depth=self.facts.depth[last],
            first=self.facts.first[last],
            footlike=bool(FOOT_NAME.search(foot)),
        )
        chain.reach_m = self.reach(chain)
        return chain, None

    def names(self, chain: _Chain) -> list[str]:
        """The names of a chain's joints, trunk first."""
        return [self.model.names[j] for j in self.facts.joints_to(chain.last)]

    def shown(self, chain: _Chain) -> str:
        """A chain's joint names for a note (the first and last of a long chain)."""
        if chain.depth <= _NOTE_JOINTS:
            return ", ".join(self.names(chain))
        names = self.model.names
        return f"{names[chain.first]}, ..., {names[chain.last]} ({chain.depth} joints)"

    def foot_body(self, frame_id: int, q: np.ndarray | None = None) -> np.ndarray:
        if q is None:
            placement = self.oMf[frame_id]
            trunk = self.oMtrunk
        else:
            data = pinocchio_data(self.model)
            pin.framesForwardKinematics(self.model, data, q)
            placement = data.oMf[frame_id]
            trunk = data.oMf[self.trunk_id]
        return np.array(trunk.actInv(placement).translation, dtype=float)

    def make_leg(
        self,
        number: int,
        name: str,
        chain: _Chain,
        nominal_joints: np.ndarray | None = None,
        nominal_foot: np.ndarray | None = None,
    ) -> Leg:
        model = self.model
        hip = self.hip_body(chain)
        y = float(hip.translation[1])
        side = "left" if y > 1e-9 else "right" if y < -1e-9 else "center"
        joints = self.facts.joints_to(chain.last)
        return Leg(
            number=number,
            name=name,
            side=side,
            joint_names=tuple(model.names[j] for j in joints),
            joint_ids=tuple(joints),
            idx_q=tuple(int(model.idx_qs[j]) for j in joints),
            idx_v=tuple(int(model.idx_vs[j]) for j in joints),
            foot_frame=self.model.frames[chain.frame_id].name,
            foot_frame_id=chain.frame_id,
            hip_position_body=np.array(hip.translation, dtype=float),
            hip_rotation_body=np.array(hip.rotation, dtype=float),
            nominal_joints_rad=nominal_joints,
            nominal_foot_body=nominal_foot,
            foot_source=chain.source,
        )


# --------------------------------------------------------------------------- feet
def _is_joint_axis(model: pin.Model, frame_id: int) -> bool:
    """Whether a frame is a link whose origin is its moving joint's axis (no foot frame)."""
    frame = model.frames[frame_id]
    return (
        frame.type == pin.FrameType.BODY
        and float(np.linalg.norm(frame.placement.translation)) < _AT_JOINT_M
    )


def _locate_foot(
    state: _Discovery,
    chain: _Chain,
    offset: tuple[float, float, float] | None = None,
    mesh_dirs: tuple[Path, ...] = (),
    *,
    named: bool = False,
) -> None:
    """Set a chain's foot point and its source (or why there is none).

    ``named``: the foot was named by a leg map; a link without geometry then keeps its origin.
    """
    model = state.model
    frame = model.frames[chain.frame_id]
    if offset is not None:
        chain.point_joint_m = np.asarray(frame.placement.act(np.asarray(offset, dtype=float)))
        shown = ", ".join(f"{x:g}" for x in offset)
        chain.source = f"the leg map's foot_offset ({shown}) m in frame {frame.name!r}"
        return
    links = state.bodies.get(chain.last, [])
    hip = state.oMi[chain.last].actInv(state.oMi[chain.first]).translation
    if not _is_joint_axis(model, chain.frame_id):
        origin = float(np.linalg.norm(frame.placement.translation))
        if not named and not chain.footlike:
            # a leaf not named like a foot that ends short of its body's geometry (ANYmal's
            # adapter, fixed just below the knee, with the foot sphere at the shank's tip)
            found, _ = infer_foot(state.tree.xml, links, hip, state.tree.path, mesh_dirs)
            if found is not None and float(np.linalg.norm(found.point_joint_m)) > (
                BEYOND_FRAME * origin + _AT_JOINT_M
            ):
                chain.point_joint_m = found.point_joint_m
                chain.source = (
                    f"{found.source} (link {frame.name!r}, not named like a foot, ends "
                    f"{origin:.3f} m from joint {model.names[chain.last]!r})"
                )
                return
        chain.source = f"frame {frame.name!r}"
        return
    found, problems = infer_foot(state.tree.xml, links, hip, state.tree.path, mesh_dirs)
    if found is None and named and not problems:
        chain.source = f"frame {frame.name!r} (named by the leg map; it has no geometry)"
        return
    if found is None:
        why = "; ".join(problems) or "it has no collision or visual geometry to take it from"
        chain.no_foot = (
            f"link {frame.name!r} has no foot frame (its origin is the axis of joint "
            f"{model.names[chain.last]!r}) and {why}"
        )
        chain.source = f"the origin of link {frame.name!r} (no foot found)"
        return
    chain.point_joint_m = found.point_joint_m
    chain.source = found.source


def _foot_point_joint(state: _Discovery, chain: _Chain) -> np.ndarray:
    """The chain's foot point (or its frame's origin) in the last joint's frame, m, (3,)."""
    if chain.point_joint_m is not None:
        return chain.point_joint_m
    return np.asarray(state.model.frames[chain.frame_id].placement.translation, dtype=float)


def _add_foot_frames(state: _Discovery, chains: list[_Chain]) -> None:
    """Give every inferred foot an operational frame; the chains then point to it."""
    added = False
    for chain in chains:
        if chain.point_joint_m is None:
            continue
        link = state.model.frames[chain.frame_id].name
        name = foot_frame_name(state.model, link)
        chain.frame_id = add_foot_frame(state.model, name, chain.last, chain.point_joint_m)
        chain.foot = name
        added = True
    if added:
        state.refresh()


def _refuse_footless(state: _Discovery, chains: list[_Chain], labels: list[str]) -> None:
    items = [
        f"{label}: {chain.no_foot}"
        for label, chain in zip(labels, chains, strict=True)
        if chain.no_foot is not None
    ]
    if items:
        raise ModelError(
            item_list(
                f"{state.tree.path.name}: {len(items)} leg(s) without a foot point; give each "
                "a foot in a leg map: foot = the link, foot_offset = [x, y, z], the contact "
                "point in that link's frame, m (docs/legmap.md), or add a foot link to the URDF "
                "(a chain that is not a leg: list its leaf in the leg map's not_legs)",
                items,
            )
        )


# --------------------------------------------------------------------------- legs or not
def _workspace_samples(state: _Discovery, chain: _Chain) -> np.ndarray:
    """(k, n) joint values sampling a chain's joint ranges (limits cut to +-pi)."""
    model = state.model
    idx = [int(model.idx_qs[j]) for j in state.facts.joints_to(chain.last)]
    lo = np.maximum(np.asarray(model.lowerPositionLimit)[idx], -np.pi)
    hi = np.minimum(np.asarray(model.upperPositionLimit)[idx], np.pi)
    hi = np.maximum(hi, lo)
    if len(idx) <= _GRID_JOINTS:
        axes = [np.linspace(a, b, _GRID_VALUES) for a, b in zip(lo, hi, strict=True)]
        grid = np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(idx))
    else:
        rng = np.random.default_rng(len(idx))
        grid = lo + (hi - lo) * rng.random((_RANDOM_SAMPLES, len(idx)))
    return np.vstack([grid, state.q0[idx]])


def _lowest_z(state: _Discovery, chain: _Chain) -> float:
    """The lowest height the chain's foot point reaches, trunk frame, m."""
    model = state.model
    idx = [int(model.idx_qs[j]) for j in state.facts.joints_to(chain.last)]
    point = _foot_point_joint(state, chain)
    data = pinocchio_data(model)
    q = state.q0.copy()
    lowest = np.inf
    for values in _workspace_samples(state, chain):
        q[idx] = values
        pin.forwardKinematics(model, data, q)
        z = state.oMtrunk.actInv(data.oMi[chain.last].act(point))[2]
        lowest = min(lowest, float(z))
    return lowest


def _reaching_ground(
    state: _Discovery, chains: list[_Chain], not_legs: tuple[str, ...]
) -> tuple[list[_Chain], list[str]]:
    """The chains that are legs (they reach the ground) and why the others are not."""
    left_out: list[str] = []
    kept = []
    for chain in chains:
        if chain.foot in not_legs:
            left_out.append(f"{chain.foot}: not a leg: named in the leg map's not_legs")
        else:
            kept.append(chain)
    if len(kept) < 2:
        return kept, left_out
    lowest = np.array([_lowest_z(state, chain) for chain in kept])
    hips = np.array([state.hip_body(chain).translation[2] for chain in kept])
    # the ground: the lowest point at least two chains reach (legs come in pairs; one long
    # arm reaching lower does not set it), the depth: of the chain that sets it
    second = int(np.argsort(lowest, kind="stable")[1])
    ground = float(lowest[second])
    tolerance = GROUND_TOLERANCE * max(float(hips[second]) - ground, 0.0)
    legs = []
    for chain, low in zip(kept, lowest, strict=True):
        if low <= ground + tolerance:
            legs.append(chain)
            continue
        left_out.append(
            f"{chain.foot}: not a leg: its chain ({state.shown(chain)}) cannot reach the "
            f"ground: its lowest point is {low - ground:.3f} m above the ground the legs "
            f"reach ({-ground:.3f} m below the trunk's origin); a leg map's [[legs]] can name "
            "it as a foot"
        )
    return legs, left_out


def _pick(chains: list[_Chain]) -> tuple[_Chain, str]:
    """The foot among chains of one leg, and why it won."""
    best = max(chains, key=lambda c: (c.depth, c.footlike, c.reach_m))
    others = [c for c in chains if c is not best]
    if others and all(c.depth < best.depth for c in others):
        why = "the deepest chain"
    elif best.footlike and any(not c.footlike for c in others):
        why = "the leaf named like a foot"
    else:
        why = "the leaf farthest from the hip"
    return best, why


def _auto_chains(state: _Discovery) -> tuple[list[_Chain], list[str], list[str]]:
    tree = state.tree
    notes: list[str] = []
    candidates: list[_Chain] = []
    for link in tree.leaves:
        frame_id = state.frame_ids.get(link)
        if frame_id is None:  # pragma: no cover - every link is a frame in Pinocchio
            notes.append(f"{link}: not a frame of the model")
            continue
        chain, bad = state.chain_to(link, frame_id)
        if chain is None:
            notes.append(f"{link}: {bad}")
            continue
        candidates.append(chain)

    # 1. a chain that is a strict prefix of another chain ends inside that leg: its last joint
    # is a strict ancestor of another chain's. Marking the ancestors of the deepest chains
    # first, each joint is marked once, by the deepest chain below it.
    deepest_below: dict[int, _Chain] = {}
    parents, root = state.facts.parents, state.facts.root
    for chain in sorted(candidates, key=lambda c: -c.depth):
        joint = parents[chain.last]
        while joint > root and joint not in deepest_below:
            deepest_below[joint] = chain
            joint = parents[joint]
    kept = []
    for chain in candidates:
        other = deepest_below.get(chain.last)
        if other is not None:
            notes.append(
                f"{chain.foot}: not a foot, it hangs from the leg to {other.foot!r} (its "
                f"chain {state.shown(chain)} is the start of that leg's)"
            )
        else:
            kept.append(chain)
    # 2-3. chains sharing their first joint are one leg
    groups: dict[int, list[_Chain]] = {}
    for chain in kept:
        groups.setdefault(chain.first, []).append(chain)
    chosen = []
    for group in groups.values():
        best, why = _pick(group)
        for other in group:
            if other is not best:
                shared = "the same joints" if other.last == best.last else "the hip joint"
                notes.append(
                    f"{other.foot}: not a foot, it shares {shared} with {best.foot!r}, "
                    f"which is {why}"
                )
        chosen.append(best)
    # 4. named feet outvote unnamed leaves
    left_out = []
    if sum(c.footlike for c in chosen) >= 2 and not all(c.footlike for c in chosen):
        named = ", ".join(c.foot for c in chosen if c.footlike)
        for chain in chosen:
            if not chain.footlike:
                left_out.append(
                    f"{chain.foot}: not a leg: the feet of the other legs are named like feet "
                    f"({named}) and this leaf is not; a leg map's [[legs]] can name it as a foot"
                )
        chosen = [c for c in chosen if c.footlike]

    def front_to_rear_left_to_right(chain: _Chain) -> tuple[float, float]:
        hip = state.hip_body(chain).translation
        return -round(float(hip[0]), 6), -round(float(hip[1]), 6)

    chosen.sort(key=front_to_rear_left_to_right)
    return chosen, notes, left_out


def _frame_suggestions(model: pin.Model, tree: UrdfTree, name: str) -> str:
    frames = [f.name for f in model.frames]
    close = difflib.get_close_matches(name, frames, n=3, cutoff=0.5)
    hint = f"; close names: {', '.join(close)}" if close else ""
    return f"{hint}; the leaf links are: {', '.join(tree.leaves)}"


def _map_chains(
    state: _Discovery, leg_map: LegMap
) -> list[tuple[LegSpec, _Chain]]:
    model, tree = state.model, state.tree
    out = []
    owner: dict[int, str] = {}
    for number, spec in enumerate(leg_map.legs, start=1):
        label = f"{leg_map.label}: leg {number}" + (f" ({spec.name})" if spec.name else "")
        frame_id = state.frame_ids.get(spec.foot)
        if frame_id is None:
            raise ModelError(
                f"{label} names foot {spec.foot!r}, which is not a link or frame of "
                f"{tree.path.name}{_frame_suggestions(model, tree, spec.foot)}"
            )
        chain, bad = state.chain_to(spec.foot, frame_id)
        if chain is None:
            raise ModelError(f"{label}: the chain to foot {spec.foot!r} is not a leg: {bad}")
        joints = state.facts.joints_to(chain.last)
        for joint in joints:
            joint_name = model.names[joint]
            if joint in owner:
                raise ModelError(
                    f"{label}: foot {spec.foot!r} shares joint {joint_name!r} with the leg of "
                    f"foot {owner[joint]!r}; legs must be separate chains from the trunk"
                )
            owner[joint] = spec.foot
        out.append((spec, chain))
    return out


def _nominal_from_spec(
    state: _Discovery, spec: LegSpec, chain: _Chain, label: str
) -> tuple[np.ndarray | None, np.ndarray | None]:
    model = state.model
    joints = None
    foot = None
    if spec.joints_rad is not None:
        joints = np.asarray(spec.joints_rad, dtype=float)
        if joints.size != chain.depth:
            raise ModelError(
                f"{label}: joints_rad has {joints.size} angles but the leg has "
                f"{chain.depth} joints ({state.shown(chain)})"
            )
        chain_joints = state.facts.joints_to(chain.last)
        for value, joint in zip(joints, chain_joints, strict=True):
            name = model.names[joint]
            index = int(model.idx_qs[joint])
            lo, hi = model.lowerPositionLimit[index], model.upperPositionLimit[index]
            if not lo - 1e-9 <= value <= hi + 1e-9:
                raise ModelError(
                    f"{label}: joints_rad puts joint {name!r} at {value:g}, outside its limits "
                    f"[{lo:g}, {hi:g}]"
                )
        q = state.q0.copy()
        q[[int(model.idx_qs[j]) for j in chain_joints]] = joints
        foot = state.foot_body(chain.frame_id, q)
    if spec.foot_body_m is not None:
        given = np.asarray(spec.foot_body_m, dtype=float)
        if foot is not None and not np.allclose(given, foot, atol=1e-6):
            raise ModelError(
                f"{label}: joints_rad puts the foot at ({', '.join(f'{x:.4f}' for x in foot)}) "
                f"m but foot_body_m says ({', '.join(f'{x:.4f}' for x in given)}) m; give one"
            )
        foot = given
    return joints, foot


def discover_legs(
    model: pin.Model,
    tree: UrdfTree,
    leg_map: LegMap | None = None,
    *,
    mesh_dirs: tuple[Path, ...] = (),
) -> tuple[tuple[Leg, ...], tuple[str, ...], tuple[str, ...]]:
    """Find the legs of a model and their feet.

    A leg whose foot link is the child of its last moving joint (its origin is that joint's
    axis, not a contact point) gets its foot from the link's geometry or the leg map's
    ``foot_offset`` (:mod:`hexdyn.model.foot_inference`), added to the model as an operational
    frame (``{link}_foot``), which every later computation uses as the foot frame. Without a
    leg map's ``[[legs]]``, a chain is a leg only where its foot can reach the ground (within
    :data:`GROUND_TOLERANCE` of the depth the chains reach; heads, arms and tails cannot).

    Args:
        model: the Pinocchio model built from the tree's URDF (inferred feet are added to it).
        tree: the URDF's tree (its root link is the trunk).
        leg_map: names the feet and orders the legs; None to find them from the tree.
        mesh_dirs: more folders to look for meshes in.

    Returns:
        The legs (numbered from 1, in the leg map's order or front to rear, left before right),
        the notes on the leaf links not taken as feet, and the chains left out as not legs
        (one line each, with the reason).

    Raises:
        ModelError: no leg found (the message lists every chain and why it was not taken); a
            leg map names a frame that does not exist, a foot rigidly attached to the trunk,
            legs sharing a joint, or a nominal stance outside the joint limits; a leg has no
            foot frame and its geometry gives no foot point (one line per leg, naming the leg
            map's ``foot_offset``).
    """
    state = _Discovery(model, tree)
    nominal: list[tuple[np.ndarray | None, np.ndarray | None]] = []
    names: list[str | None] = []
    left_out: list[str] = []
    if leg_map is not None and leg_map.legs:
        pairs = _map_chains(state, leg_map)
        chains = [chain for _, chain in pairs]
        labels = []
        for number, (spec, chain) in enumerate(pairs, start=1):
            _locate_foot(state, chain, spec.foot_offset, mesh_dirs, named=True)
            named = f" ({spec.name})" if spec.name else ""
            labels.append(f"{leg_map.label}: leg {number}{named}")
        _refuse_footless(state, chains, labels)
        _add_foot_frames(state, chains)
        for number, (spec, chain) in enumerate(pairs, start=1):
            label = f"{leg_map.label}: leg {number}"
            nominal.append(_nominal_from_spec(state, spec, chain, label))
            names.append(spec.name)
        notes: list[str] = []
    else:
        chains, notes, left_out = _auto_chains(state)
        for chain in chains:
            _locate_foot(state, chain, None, mesh_dirs)
        not_legs = leg_map.not_legs if leg_map is not None else ()
        chains, grounded_out = _reaching_ground(state, chains, not_legs)
        left_out += grounded_out
        if not chains:
            lines = [*notes, *left_out] or ["(the URDF has no leaf links)"]
            raise ModelError(
                item_list(
                    f"{tree.path}: no legs found (a leg is a chain of one-DoF joints from the "
                    f"trunk {tree.root!r} to a leaf link that reaches the ground; a leg map "
                    "can name other feet). Chains examined",
                    lines,
                )
            )
        labels = [
            f"leg {number} ({_common_prefix(state.names(chain)) or chain.foot})"
            for number, chain in enumerate(chains, start=1)
        ]
        _refuse_footless(state, chains, labels)
        _add_foot_frames(state, chains)
        nominal = [(None, None)] * len(chains)
        names = [None] * len(chains)

    legs = []
    used: set[str] = set()
    for number, (chain, (joints, foot), given) in enumerate(
        zip(chains, nominal, names, strict=True), start=1
    ):
        name = given or _common_prefix(state.names(chain)) or chain.foot
        if name in used:
            name = chain.foot
        used.add(name)
        legs.append(state.make_leg(number, name, chain, joints, foot))
    return tuple(legs), tuple(notes), tuple(left_out)


__all__ = ["FOOT_NAME", "discover_legs"]
