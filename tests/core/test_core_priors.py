"""The semantic priors table: chances from counts, its file, and the command that counts training scenes."""

import json
from pathlib import Path

import pytest

from ogamus.core.errors import ConfigError
from ogamus.core.priors import SemanticPriors, load_priors

TABLE = SemanticPriors(
    rooms={"kitchen": 10, "bathroom": 10},
    presence={"kitchen": {"fridge": 10, "soapbar": 2}, "bathroom": {"toilet": 10, "soapbar": 10}},
    instances={"kitchen": {"fridge": 10, "countertop": 20}, "bathroom": {"countertop": 10}},
    hosting={"kitchen": {"apple": {"fridge": 6, "countertop": 2}}, "bathroom": {"soapbar": {"countertop": 9}}},
)


def test_host_chance_is_smoothed_per_instance_and_pooled_without_a_room() -> None:
    assert TABLE.host_chance("apple", "fridge", "kitchen") == pytest.approx(6.5 / 11)
    assert TABLE.host_chance("apple", "countertop", "kitchen") == pytest.approx(2.5 / 21)
    assert TABLE.host_chance("apple", "countertop") == pytest.approx(2.5 / 31)  # pooled: 2 of 30 instances
    never = TABLE.host_chance("apple", "countertop", "bathroom")
    assert 0.0 < never < TABLE.host_chance("apple", "countertop", "kitchen")
    assert TABLE.host_chance("apple", "sofa", "kitchen") < never  # a host never counted at all


def test_the_room_posterior_follows_what_was_seen() -> None:
    assert TABLE.room_posterior([]) == {"bathroom": 0.5, "kitchen": 0.5}
    assert TABLE.room_posterior(["fridge"])["kitchen"] > 0.9
    assert TABLE.room_posterior(["soapbar"])["bathroom"] > 0.7
    assert TABLE.room_posterior(["soapbar", "fridge"])["kitchen"] > 0.5


def test_expected_hosts_counts_holders_per_room() -> None:
    assert TABLE.expected_hosts("apple", "kitchen") == pytest.approx(0.8)
    assert TABLE.expected_hosts("apple", "bathroom") == 0.0


def test_the_file_round_trips_and_bad_files_say_what_came(tmp_path: Path) -> None:
    path = tmp_path / "p.json"
    path.write_text(json.dumps(TABLE.to_dict()))
    again = load_priors(path)
    assert again.host_chance("apple", "fridge", "kitchen") == TABLE.host_chance("apple", "fridge", "kitchen")
    (tmp_path / "bad.json").write_text(json.dumps({"format": "something else", "version": 1}))
    with pytest.raises(ConfigError, match=r"expected format 'ogamus\.priors'"):
        load_priors(tmp_path / "bad.json")
    with pytest.raises(ConfigError, match="no semantic priors"):
        load_priors(tmp_path / "missing.json")
    with pytest.raises(ConfigError, match="rooms"):
        SemanticPriors(rooms={}, presence={}, instances={}, hosting={})


def test_the_shipped_table_comes_from_the_training_split_and_knows_the_kitchen() -> None:
    shipped = load_priors()
    assert shipped.source["split"] == "train"
    assert set(shipped.rooms) == {"kitchen", "living_room", "bedroom", "bathroom"}
    # learned, not written: apples were found in fridges far more often, per instance, than on chairs
    assert shipped.host_chance("apple", "fridge", "kitchen") > 5 * shipped.host_chance("apple", "chair", "kitchen")


def test_counting_scenes_matches_the_scene_and_refuses_other_splits() -> None:
    from ogamus.eval.priors import count_scenes, parse_seeds
    from ogamus.sim.scene import generate_scene

    with pytest.raises(ConfigError, match="training scenes only"):
        parse_seeds("998-1001")
    assert parse_seeds("3,1-2") == [1, 2, 3]
    table = count_scenes(["kitchen"], [0])
    scene = generate_scene("kitchen", 0)
    assert table.rooms == {"kitchen": 1}
    fridges = scene.of_type("fridge")
    assert table.instances["kitchen"]["fridge"] == len(fridges)
    inside = {o.type for o in scene.objects if o.parent in {f.id for f in fridges}}
    for cls in inside:
        assert table.hosting["kitchen"][cls]["fridge"] >= 1
    for cls, hosts in table.hosting["kitchen"].items():
        for host, n in hosts.items():
            assert n <= table.instances["kitchen"][host], (cls, host)
    assert table.source["seeds"] == "0" and table.source["split"] == "train"
