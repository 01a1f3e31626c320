"""The simulated dataset presets compose, parse into town specs and split as documented (no simulation)."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hydra import compose, initialize_config_dir
from hydra.utils import instantiate
from omegaconf import OmegaConf

from trailtr_pl.sim.osm import OSM_AREAS
from trailtr_pl.sim.source import SimTownSource
from trailtr_pl.sources.combined import CombinedSource

CONF = Path(__file__).resolve().parents[1] / "conf"
PRESETS = ("sim_grid", "sim_grid_original", "sim_organic", "sim_organic_original", "sim_organic_lefthand",
           "sim_organic_wide", "sim_osm", "sim_osm_original")
# Composed too, but their training split combines sources (tested on its own below).
COMBINED = ("sim_mixed", "sim_organic_plus_wide", "sim_organic_plus_wide_rates", "sim_organic_plus_wide_centred",
            "sim_organic_plus_wide_scenes", "sim_organic_plus_wide_scenes_rates", "sim_organic_short",
            "sim_organic_plus_wide_short", "sim_coverage")


@pytest.fixture(scope="module")
def presets(tmp_path_factory) -> dict[str, dict]:
    # Only the dataset and sensor groups: the presets must not depend on the rest of the training config.
    conf = tmp_path_factory.mktemp("conf")
    for group in ("dataset", "sensor_source"):
        shutil.copytree(CONF / group, conf / group)
    (conf / "root.yaml").write_text("defaults:\n  - _self_\n  - dataset: sim_organic\n"
                                    "  - sensor_source: camera_lidar\n")
    with initialize_config_dir(config_dir=str(conf), version_base="1.3"):
        return {name: OmegaConf.to_container(compose(config_name="root", overrides=[f"dataset={name}"]).dataset,
                                             resolve=True) for name in PRESETS + COMBINED}


def sources(preset: dict) -> dict[str, SimTownSource]:
    return {split: instantiate(spec, _convert_="all") for split, spec in preset["splits"].items()}


@pytest.mark.parametrize("name", PRESETS)
def test_preset_builds_sources_for_all_splits(presets, name):
    preset = presets[name]
    assert preset["name"] == name
    built = sources(preset)
    assert set(built) == {"train", "val", "test"}
    for source in built.values():
        assert source.sensor.name == "camera_lidar"
        assert source.towns


@pytest.mark.parametrize("name", ["sim_grid", "sim_organic", "sim_organic_wide", "sim_osm"])
def test_disjoint_presets_use_different_networks_per_split(presets, name):
    built = sources(presets[name])
    networks = {split: {(t.network, t.network_seed) for t in s.towns} for split, s in built.items()}
    assert not networks["train"] & networks["val"] and not networks["train"] & networks["test"]
    assert not networks["val"] & networks["test"]


@pytest.mark.parametrize("name", ["sim_grid_original", "sim_organic_original", "sim_osm_original"])
def test_original_presets_rerun_the_training_towns_with_other_seeds(presets, name):
    built = sources(presets[name])
    assert built["val"].towns == built["train"].towns == built["test"].towns
    assert len({built[split].seed for split in built}) == 3


def test_lefthand_preset_drives_on_the_left_everywhere(presets):
    for source in sources(presets["sim_organic_lefthand"]).values():
        assert all(town.lefthand for town in source.towns)
    for source in sources(presets["sim_organic"]).values():
        assert not any(town.lefthand for town in source.towns)


def test_short_preset_cuts_the_organic_evaluation_towns_into_short_recordings(presets):
    from trailtr_pl.sources.windows import RecordingWindowsSource

    short, organic = sources(presets["sim_organic_short"]), sources(presets["sim_organic"])
    assert short["train"].towns == organic["train"].towns  # trains as sim_organic does
    for split in ("val", "test"):
        assert isinstance(short[split], RecordingWindowsSource)
        assert short[split].source.towns == organic[split].towns
        assert (short[split].seconds, short[split].count, short[split].margin_s) == (15.0, 8, 60.0)


def test_plus_wide_short_preset_trains_on_whole_and_cut_training_towns(presets):
    from trailtr_pl.sources.windows import RecordingWindowsSource

    built, plus_wide = sources(presets["sim_organic_plus_wide_short"]), sources(presets["sim_organic_plus_wide"])
    assert set(built["train"].sources) == {"town", "wide", "town_short", "wide_short"}
    for whole in ("town", "wide"):
        cut = built["train"].sources[f"{whole}_short"]
        assert isinstance(cut, RecordingWindowsSource)
        assert cut.source.towns == built["train"].sources[whole].towns == plus_wide["train"].sources[whole].towns
    assert built["val"].towns == plus_wide["val"].towns and built["test"].towns == plus_wide["test"].towns


def test_mixed_preset_adds_real_street_towns_to_the_organic_training_towns(presets):
    mixed, organic = sources(presets["sim_mixed"]), sources(presets["sim_organic"])
    assert presets["sim_mixed"]["name"] == "sim_mixed"
    # Validated and tested exactly as sim_organic, so its models compare with the quickstart's.
    for split in ("val", "test"):
        assert presets["sim_mixed"]["splits"][split] == presets["sim_organic"]["splits"][split]
    train = mixed["train"]
    assert isinstance(train, CombinedSource) and set(train.sources) == {"generated", "real"}
    generated, real = train.sources["generated"], train.sources["real"]
    assert generated.towns == organic["train"].towns and generated.seed == organic["train"].seed
    assert all(town.network.kind == "osm" for town in real.towns)
    # Every shipped real-street network but the small Forschungskreuzung, half inside braunschweig_north.
    assert {town.network.name for town in real.towns} == set(OSM_AREAS) - {"braunschweig_fokr"}
    # Every town of sim_osm (crops included) trains here; the real towns simulate as the generated ones.
    osm = sources(presets["sim_osm"])
    assert {t.network for s in osm.values() for t in s.towns} <= {t.network for t in real.towns}
    specs = presets["sim_mixed"]["splits"]["train"]["sources"]
    assert {k: v for k, v in specs["real"].items() if k != "towns"} == \
        {k: v for k, v in specs["generated"].items() if k != "towns"}
    assert real.sensor.name == "camera_lidar"
    assert len({t.name for t in generated.towns + real.towns}) == len(generated.towns) + len(real.towns)


def test_wide_presets_train_on_wide_roads_and_validate_as_sim_organic(presets):
    organic, wide = sources(presets["sim_organic"]), sources(presets["sim_organic_wide"])
    assert all(town.network.road_types == "wide" for town in wide["train"].towns)
    # The same network seeds and growth settings as sim_organic's training towns, only the road types differ.
    assert [(t.network_seed, t.network.iterations) for t in wide["train"].towns] == \
        [(t.network_seed, t.network.iterations) for t in organic["train"].towns]
    both = sources(presets["sim_organic_plus_wide"])
    assert isinstance(both["train"], CombinedSource)
    assert both["train"].sources["town"].towns == organic["train"].towns
    assert both["train"].sources["wide"].towns == wide["train"].towns
    for preset in ("sim_organic_wide", "sim_organic_plus_wide"):
        for split in ("val", "test"):
            assert presets[preset]["splits"][split] == presets["sim_organic"]["splits"][split]


def test_rates_preset_records_the_plus_wide_towns_at_three_steps(presets):
    plain, rates = sources(presets["sim_organic_plus_wide"]), sources(presets["sim_organic_plus_wide_rates"])
    steps = []
    for part in ("town", "wide"):
        towns, same = rates["train"].sources[part].towns, plain["train"].sources[part].towns
        # The same towns (networks, seeds, demand), only the simulation step differs.
        assert [(t.name, t.network, t.network_seed, t.demand) for t in towns] == \
            [(t.name, t.network, t.network_seed, t.demand) for t in same]
        steps += [t.simulation.step_s for t in towns]
    assert sorted(steps) == [0.1, 0.1, 0.1, 0.2, 0.2, 0.2, 0.5, 0.5]
    for split in ("val", "test"):
        assert presets["sim_organic_plus_wide_rates"]["splits"][split] == presets["sim_organic"]["splits"][split]
        assert {t.simulation.step_s for t in rates[split].towns} == {0.5}


def test_centred_preset_turns_the_sublane_model_off_in_half_of_the_plus_wide_towns(presets):
    plain, centred = sources(presets["sim_organic_plus_wide"]), sources(presets["sim_organic_plus_wide_centred"])
    resolutions = []
    for part in ("town", "wide"):
        towns, same = centred["train"].sources[part].towns, plain["train"].sources[part].towns
        # The same towns (networks, seeds, demand, step), only the lateral model differs.
        assert [(t.name, t.network, t.network_seed, t.demand, t.simulation.step_s) for t in towns] == \
            [(t.name, t.network, t.network_seed, t.demand, t.simulation.step_s) for t in same]
        resolutions += [t.simulation.lateral_resolution_m for t in towns]
        assert {t.simulation.lateral_resolution_m for t in same} == {0.8}
    assert sorted(resolutions) == [-1, -1, -1, -1, 0.8, 0.8, 0.8, 0.8]
    for split in ("val", "test"):
        assert presets["sim_organic_plus_wide_centred"]["splits"][split] == presets["sim_organic"]["splits"][split]


def test_scenes_preset_adds_four_scene_towns_to_the_plus_wide_towns(presets):
    plain, scenes = sources(presets["sim_organic_plus_wide"]), sources(presets["sim_organic_plus_wide_scenes"])
    assert set(scenes["train"].sources) == {"town", "wide", "scenes"}
    for part in ("town", "wide"):
        assert presets["sim_organic_plus_wide_scenes"]["splits"]["train"]["sources"][part] == \
            presets["sim_organic_plus_wide"]["splits"]["train"]["sources"][part]
        assert plain["train"].sources[part].scenes is None
    added = scenes["train"].sources["scenes"]
    assert added.scenes is not None and added.scenes.radius_m == 60.0
    assert (added.scenes.min_seconds, added.scenes.max_seconds) == (3.0, 10.0)
    fleet_towns = {(t.network, t.network_seed) for part in ("town", "wide") for t in plain["train"].sources[part].towns}
    # Networks of the training towns (never the validation or test ones), with new traffic on them.
    assert len(added.towns) == 4 and {(t.network, t.network_seed) for t in added.towns} <= fleet_towns
    assert {t.sim_seed for t in added.towns} == {1}
    for split in ("val", "test"):
        assert presets["sim_organic_plus_wide_scenes"]["splits"][split] == presets["sim_organic"]["splits"][split]


def test_scenes_rates_preset_is_the_scenes_preset_at_real_sensor_rates(presets):
    scenes, both = presets["sim_organic_plus_wide_scenes"], presets["sim_organic_plus_wide_scenes_rates"]
    rates = presets["sim_organic_plus_wide_rates"]
    train = both["splits"]["train"]["sources"]
    assert set(train) == {"town", "wide", "scenes"}
    for part in ("town", "wide"):  # the fleet towns exactly as the rates preset records them
        assert train[part] == rates["splits"]["train"]["sources"][part]
    built = sources(both)["train"].sources["scenes"]
    plain = sources(scenes)["train"].sources["scenes"]
    # The same scene towns and recorder, only the simulation step differs: 10 and 5 Hz, as NGSIM and inD record.
    assert built.scenes == plain.scenes
    assert [(t.name, t.network, t.network_seed, t.sim_seed, t.demand) for t in built.towns] == \
        [(t.name, t.network, t.network_seed, t.sim_seed, t.demand) for t in plain.towns]
    assert sorted(t.simulation.step_s for t in built.towns) == [0.1, 0.1, 0.2, 0.2]
    assert {t.simulation.step_s for t in plain.towns} == {0.5}
    for split in ("val", "test"):
        assert both["splits"][split] == presets["sim_organic"]["splits"][split]


def test_coverage_preset_adds_two_motorway_scene_towns(presets):
    rates, coverage = presets["sim_organic_plus_wide_scenes_rates"], presets["sim_coverage"]
    train = coverage["splits"]["train"]["sources"]
    assert set(train) == {"town", "wide", "scenes", "motorway_scenes"}
    for part in ("town", "wide", "scenes"):  # the rates preset's twelve towns, their sample times stamped off
        assert train[part] == {**rates["splits"]["train"]["sources"][part], "clock_jitter_s": 0.0005}
    assert train["motorway_scenes"]["clock_jitter_s"] == 0.0005
    motorway = sources(coverage)["train"].sources["motorway_scenes"]
    assert motorway.scenes == sources(rates)["train"].sources["scenes"].scenes
    towns = {t.name: t for t in motorway.towns}
    assert set(towns) == {"bremen_highway_scenes", "a10kw_scenes"}
    assert towns["bremen_highway_scenes"].network.name == "bremen_highway"
    assert towns["bremen_highway_scenes"].network.speed_factor == 0.6
    assert towns["a10kw_scenes"].network.speed_factor == 1.0
    assert sorted(t.simulation.step_s for t in towns.values()) == [0.1, 0.2]
    assert {t.demand.period_s for t in towns.values()} == {1.0}
    # Real street layouts that no validation or test town uses; evaluation stays on the generated towns.
    for split in ("val", "test"):
        assert coverage["splits"][split] == presets["sim_organic"]["splits"][split]


def test_mixed_preset_splits_are_disjoint(presets):
    built = sources(presets["sim_mixed"])
    train = built["train"].sources
    networks = {"train": {(t.network, t.network_seed) for s in train.values() for t in s.towns}}
    networks |= {split: {(t.network, t.network_seed) for t in built[split].towns} for split in ("val", "test")}
    assert not networks["train"] & networks["val"] and not networks["train"] & networks["test"]
    assert not networks["val"] & networks["test"]
    assert all(t.network.kind == "random" for split in ("val", "test") for t in built[split].towns)


@pytest.mark.slow
def test_sim_organic_val_split_builds(presets, tmp_path):
    from trailtr_pl.format import find_datasets, read_dataset

    sources(presets["sim_organic"])["val"].build(tmp_path)
    folders = find_datasets(tmp_path)
    assert [f.name for f in folders] == ["organic_5"]
    assert len(read_dataset(folders[0]).trails) > 10_000
