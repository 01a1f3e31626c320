"""Town specs, network specs, the OSM catalogue and the vehicle mix (no simulation)."""

from __future__ import annotations

import numpy as np
import pytest

from trailtr_pl.sim.networks import GridNetwork, OsmNetwork, RandomNetwork, network_from_dict
from trailtr_pl.sim.osm import (
    NOT_TOWNS,
    OSM_AREAS,
    available_osm_networks,
    network_projection,
    osm_network_path,
)
from trailtr_pl.sim.sumo_run import SumoError, sumo_home
from trailtr_pl.sim.town import available_networks, town_from_dict, town_to_dict
from trailtr_pl.sim.vtypes import sample_vtypes, vtypes_additional_xml


def test_town_from_dict_merges_defaults_and_round_trips():
    town = town_from_dict({"name": "a", "network": {"kind": "grid", "number": 3}, "demand": {"period_s": 4.0}},
                          defaults={"lefthand": True, "duration_s": 60.0, "demand": {"fringe_factor": 5.0}})
    assert town.network == GridNetwork(number=3)
    assert town.lefthand and town.duration_s == 60.0
    assert (town.demand.period_s, town.demand.fringe_factor) == (4.0, 5.0)
    assert town_from_dict(town_to_dict(town)) == town


def test_unknown_keys_and_kinds_are_named():
    with pytest.raises(ValueError, match="colour"):
        town_from_dict({"name": "a", "network": {"kind": "grid"}, "colour": "red"})
    with pytest.raises(ValueError, match="'hexagon'"):
        network_from_dict({"kind": "hexagon"})
    with pytest.raises(ValueError, match="arms"):
        network_from_dict({"kind": "grid", "arms": 3})
    with pytest.raises(ValueError, match="crop"):
        network_from_dict({"kind": "osm", "name": "berlin", "crop": [10, 0, 5, 20]})
    for bad in (0, -0.5, "fast", float("inf")):
        with pytest.raises(ValueError, match=rf"town 'a': network: speed_factor must be a positive number, got {bad!r}"):
            town_from_dict({"name": "a", "network": {"kind": "osm", "name": "bremen_highway", "speed_factor": bad}})


def test_unknown_osm_name_lists_the_available_ones():
    with pytest.raises(ValueError) as err:
        town_from_dict({"name": "x", "network": {"kind": "osm", "name": "atlantis"}})
    for name in available_osm_networks():
        assert name in str(err.value)
    with pytest.raises(KeyError, match="braunschweig"):
        osm_network_path("atlantis")


def test_catalogue_networks_exist_in_the_installed_sumo():
    for name in available_osm_networks():
        assert osm_network_path(name).is_file()
    names = available_networks()
    assert {"grid", "spider", "random", "osm:berlin", "osm:a10kw"} <= set(names)


def _installed_sumo_home():
    try:
        return sumo_home()
    except SumoError:
        pytest.skip("SUMO is not installed")


@pytest.mark.parametrize("name", sorted(OSM_AREAS))
def test_osm_areas_are_real_street_networks_in_the_installed_wheel(name):
    home = _installed_sumo_home()
    path = osm_network_path(name)
    assert path.is_file() and home in path.parents
    # Imported from real coordinates: a map projection, where synthetic networks have "!".
    assert network_projection(path).startswith(("+proj=utm", "+proj=tmerc")), network_projection(path)


def test_every_real_coordinate_network_of_the_wheel_is_catalogued():
    home = _installed_sumo_home()
    shipped = [p for p in home.rglob("*.net.xml*") if p.name.endswith((".net.xml", ".net.xml.gz"))]
    assert shipped, f"no road networks under {home}"
    real = {p.relative_to(home).as_posix() for p in shipped if network_projection(p).startswith("+proj=")}
    catalogued = {osm_network_path(name).relative_to(home).as_posix() for name in OSM_AREAS}
    assert real == catalogued | set(NOT_TOWNS)


def test_network_projection_tells_synthetic_networks(tmp_path):
    net = tmp_path / "x.net.xml"
    net.write_text('<net version="1.16">\n    <location netOffset="0.00,0.00" projParameter="!"/>\n</net>\n')
    assert network_projection(net) == "!"
    net.write_text("<net/>\n")
    assert network_projection(net) == ""


def test_network_specs_parse_crop_and_random_options():
    osm = network_from_dict({"kind": "osm", "name": "berlin", "crop": [1, 2, 3, 4]})
    assert osm == OsmNetwork(name="berlin", crop=(1.0, 2.0, 3.0, 4.0)) and osm.speed_factor == 1.0
    assert network_from_dict({"kind": "osm", "name": "bremen_highway", "speed_factor": "0.6"}).speed_factor == 0.6
    rand = network_from_dict({"kind": "random", "iterations": 20})
    assert isinstance(rand, RandomNetwork) and "--rand.iterations" in rand.netgenerate_args()
    assert rand.road_types == "town" and network_from_dict({"kind": "random", "road_types": "wide"}).road_types == "wide"
    with pytest.raises(ValueError, match=r"network: road_types 'huge' is not one of \['town', 'wide'\]"):
        network_from_dict({"kind": "random", "road_types": "huge"})


def test_vehicle_mix_has_realistic_sizes_and_is_seeded():
    vtypes = sample_vtypes(3, variants=5)
    assert np.isclose(vtypes["probability"].sum(), 1.0)
    assert vtypes.equals(sample_vtypes(3, variants=5)) and not vtypes.equals(sample_vtypes(4, variants=5))
    mean_width = vtypes.assign(template=vtypes["type_id"].str.rsplit("_", n=1).str[0]).groupby("template")["width"].mean()
    expected = {"motorbike": 0.8, "car": 1.8, "suv": 1.95, "van": 2.0, "truck": 2.5, "bus": 2.55}
    for template, width in expected.items():
        assert abs(mean_width[template] - width) < 0.1
    assert set(vtypes["category"]) == {"car", "truck", "bus", "motorcycle"}
    xml = vtypes_additional_xml(vtypes)
    assert xml.count("<vType ") == len(vtypes) and 'latAlignment=' in xml
