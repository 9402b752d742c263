"""A reusable conformance suite for ``ogamus.core.Env`` implementations (after dm_env's test_utils).

Use it by subclassing with a ``Test`` name and overriding two factories::

    class TestMyEnv(EnvContract):
        def make_env(self) -> Env:
            return MyEnv(...)

        def make_episode(self) -> EpisodeSpec:
            return EpisodeSpec(...)

The checks rely only on the protocol and on the action semantics every env shares: the camera tilt
is bounded (``LookUp`` must fail at some point), a failed action carries a reason, ``close`` may be
called more than once and envs are context managers.
"""

from __future__ import annotations

import numpy as np

from ogamus.core import Action, ActionKind, ActionResult, Env, EpisodeSpec, Intrinsics, Observation, Pose
from ogamus.core.types import quantize_depth


class EnvContract:
    """Mixin of protocol tests; override ``make_env`` and ``make_episode``."""

    def make_env(self) -> Env:
        raise NotImplementedError("override make_env() to return the environment under test")

    def make_episode(self) -> EpisodeSpec:
        raise NotImplementedError("override make_episode() to return an episode the environment can run")

    # ------------------------------------------------------------------ helpers

    def check_observation(self, obs: Observation, step: int) -> None:
        assert isinstance(obs, Observation)
        assert obs.step == step
        assert isinstance(obs.intrinsics, Intrinsics)
        h, w = obs.intrinsics.height, obs.intrinsics.width
        assert obs.rgb.shape == (h, w, 3) and obs.rgb.dtype == np.uint8
        assert obs.depth.shape == (h, w) and obs.depth.dtype == np.float32
        assert np.isfinite(obs.depth).all() and (obs.depth >= 0).all()
        np.testing.assert_array_equal(obs.depth, quantize_depth(obs.depth))  # replay relies on it
        assert isinstance(obs.pose, Pose)
        assert obs.time >= 0.0
        if obs.ground_truth is not None:
            assert obs.ground_truth.instance_mask.shape == (h, w)

    # ------------------------------------------------------------------ the contract

    def test_reset_returns_the_first_observation(self) -> None:
        env = self.make_env()
        try:
            obs = env.reset(self.make_episode())
            self.check_observation(obs, 0)
            assert obs.last_action is None and obs.last_result is None
            assert obs.time == 0.0
        finally:
            env.close()

    def test_step_returns_an_observation_and_a_result(self) -> None:
        env = self.make_env()
        try:
            env.reset(self.make_episode())
            action = Action(ActionKind.ROTATE_LEFT)
            out = env.step(action)
            assert isinstance(out, tuple) and len(out) == 2
            obs, result = out
            assert isinstance(result, ActionResult)
            self.check_observation(obs, 1)
            assert obs.last_action == action and obs.last_result == result
            later, _ = env.step(Action(ActionKind.ROTATE_RIGHT))
            assert later.step == 2 and later.time > obs.time
        finally:
            env.close()

    def test_a_failed_action_has_a_reason(self) -> None:
        env = self.make_env()
        try:
            env.reset(self.make_episode())
            results = [env.step(Action(ActionKind.LOOK_UP))[1] for _ in range(6)]
            failures = [r for r in results if not r.success]
            assert failures, "the camera tilt must be bounded, so LookUp fails at some point"
            assert all(isinstance(r.reason, str) and r.reason.strip() for r in failures)
        finally:
            env.close()

    def test_close_is_idempotent_and_envs_are_context_managers(self) -> None:
        env = self.make_env()
        env.reset(self.make_episode())
        env.close()
        env.close()
        with self.make_env() as managed:  # type: ignore[attr-defined]
            obs = managed.reset(self.make_episode())
            self.check_observation(obs, 0)
