import math

import numpy as np
import pytest

from ogamus.core import (
    Action,
    ActionError,
    ActionKind,
    Atom,
    Belief,
    Intrinsics,
    ObjectBelief,
    Pose,
    Registry,
    RegistryError,
    depth_to_millimetres,
    quantize_depth,
)


def test_atom_round_trip() -> None:
    atom = Atom("on", ("tomato_1", "pan_2"))
    assert str(atom) == "(on tomato_1 pan_2)"
    assert Atom.parse(str(atom)) == atom
    with pytest.raises(ValueError):
        Atom.parse("on tomato")


def test_manipulation_needs_a_finite_target() -> None:
    with pytest.raises(ActionError, match="needs a target"):
        Action(ActionKind.PICK_UP)
    with pytest.raises(ActionError, match="finite"):
        Action(ActionKind.OPEN, (0.0, math.nan, 1.0))
    with pytest.raises(ActionError, match="takes no target"):
        Action(ActionKind.MOVE_AHEAD, (0.0, 0.0, 0.0))
    with pytest.raises(ActionError, match="unknown action 'Jump'"):
        Action.parse("Jump")
    assert Action.from_dict(Action.parse("Put", [1, 2, 3]).to_dict()).target == (1.0, 2.0, 3.0)


def test_camera_axes_follow_the_documented_convention() -> None:
    pose = Pose(0.0, 0.0, 1.5, yaw=90.0, horizon=0.0)
    rot = pose.rotation()
    np.testing.assert_allclose(rot[:, 2], [0, 1, 0], atol=1e-12)  # forward along +y
    np.testing.assert_allclose(rot[:, 0], [1, 0, 0], atol=1e-12)  # right along +x
    np.testing.assert_allclose(rot[:, 1], [0, 0, -1], atol=1e-12)  # down
    looking_down = Pose(0.0, 0.0, 1.5, yaw=0.0, horizon=30.0).forward()
    assert looking_down[2] < 0
    assert np.linalg.det(rot) == pytest.approx(1.0)


def test_intrinsics_from_fov() -> None:
    k = Intrinsics.from_fov(224, 224, 90.0)
    assert k.fx == pytest.approx(112.0)
    assert Intrinsics.from_dict(k.to_dict()) == k


def test_belief_json_round_trip_is_exact() -> None:
    obj = ObjectBelief("apple_0", "apple", (0.1, 1 / 3, 0.9), (0.1, 0.1, 0.1), 2, 0.87, 1, 4, (1, 2, 3, 4), True)
    atom = Atom("close_to", ("apple_0",))
    belief = Belief(4, (obj,), ((atom, 0.95),), frozenset({atom, Atom("hand_free")}), None, Pose(1, 2, 1.5, 30, 0))
    assert Belief.from_dict(belief.to_dict()) == belief


def test_depth_quantization_round_trips_through_millimetres() -> None:
    depth = quantize_depth(np.array([[0.0, 1.23456, 70.0, np.inf]], dtype=np.float32))
    assert depth[0, 2] == 0.0 and depth[0, 3] == 0.0
    back = depth_to_millimetres(depth).astype(np.float32) / np.float32(1000.0)
    assert np.array_equal(back, depth)


def test_registry_rejects_duplicates_and_unknown_names() -> None:
    reg: Registry[object] = Registry("widget")
    reg.add("a", object)
    with pytest.raises(RegistryError, match="already registered"):
        reg.add("a", object)
    with pytest.raises(RegistryError, match="unknown widget 'b'; registered: a"):
        reg.create("b")
    with pytest.raises(RegistryError, match="no attribute"):
        reg.create("math:nope")
    assert reg.create("collections:OrderedDict") == {}
