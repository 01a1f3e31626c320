"""Real road networks (converted from OpenStreetMap) that ship inside the ``eclipse-sumo`` wheel.

``OSM_AREAS`` lists every network of the wheel that has real coordinates (a map projection in its
``<location>`` element) and passenger roads; ``NOT_TOWNS`` the one with real coordinates that has none.
The other ``*.net.xml`` files of the wheel are synthetic (projection "!"): game levels and the RiLSA
example junctions. The README lists the survey.

``build_osm_network`` re-imports one with netconvert: passenger-car edges only, optionally cropped to
a bounding box, the largest connected part, and turnarounds removed except at dead ends (the shipped
files allow U-turns at almost every junction, which no town's drivers do).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from xml.sax.saxutils import quoteattr

from trailtr_pl.sim.sumo_run import SumoError, run_sumo, sumo_binary, sumo_home


@dataclass(frozen=True)
class OsmArea:
    """One shipped network: its file under ``SUMO_HOME/tools/game`` and what it shows."""

    relative_path: str
    description: str


# Sizes are the networks' bounding boxes; crop the large ones to a town of 1-2 km².
OSM_AREAS: dict[str, OsmArea] = {
    "berlin": OsmArea("DRT/osm.net.xml", "Berlin-Adlershof (science park, Rudower Chaussee; lon 13.45-13.58, "
                                         "lat 52.42-52.46), urban streets with trams, 2.6 x 3.3 km"),
    "braunschweig": OsmArea("bs3d/bs.net.xml", "Braunschweig north of the old town (lon 10.53-10.55, "
                                               "lat 52.27-52.29), 1.6 x 2.1 km"),
    "a10kw": OsmArea("A10KW/osm.net.xml", "A10 (Suedlicher Berliner Ring) junction Koenigs Wusterhausen with its "
                                          "business park, 2.5 x 3.2 km"),
    "ingolstadt": OsmArea("fkk_in/ingolstadt.net.xml.gz", "Ingolstadt arterial junctions, 0.4 x 0.3 km"),
    "braunschweig_fokr": OsmArea("fokr_bs_demo/fokr_bs.net.xml.gz",
                                 "Braunschweig research intersection (Forschungskreuzung), 0.44 x 0.4 km, mapped in "
                                 "detail; it lies inside the braunschweig network's area"),
    "bremen_highway": OsmArea("highway/highway.net.xml",
                              "Motorway interchange south-east of Bremen (lon 8.97-9.02, lat 53.04-53.06; OSM, "
                              "edited in netedit): motorways and slip roads only, 2.7 x 1.6 km"),
}

# Networks of the wheel with real coordinates that are not towns: path under SUMO_HOME -> why.
NOT_TOWNS: dict[str, str] = {
    "tools/game/racing/spreewaldring.net.xml": "Spreewaldring race track (OSM): raceway lanes for vClass vip only, "
                                               "no passenger lanes",
}


def network_projection(path: Path) -> str:
    """``projParameter`` of a network's ``<location>`` element: a PROJ string ("+proj=utm ...") where it
    was imported from real coordinates, "!" where it is synthetic, "" where the element is missing."""
    import gzip
    import re

    opener = gzip.open if path.suffix == ".gz" else open
    with opener(path, "rt", encoding="utf-8", errors="replace") as handle:
        head = handle.read(50_000)  # the element follows the configuration comment at the top
    location = re.search(r"<location\b[^>]*>", head)
    found = re.search(r'projParameter="([^"]*)"', location.group(0)) if location else None
    return found.group(1) if found else ""


def available_osm_networks() -> list[str]:
    return sorted(OSM_AREAS)


def osm_network_path(name: str) -> Path:
    """Path of a shipped network; an unknown name raises KeyError listing the available ones."""
    if name not in OSM_AREAS:
        raise KeyError(f"unknown OSM network {name!r}; available: {', '.join(available_osm_networks())}")
    path = sumo_home() / "tools" / "game" / OSM_AREAS[name].relative_path
    if not path.is_file():
        raise FileNotFoundError(f"OSM network {name!r} is not in this SUMO installation: {path} is missing")
    return path


def build_osm_network(name: str, *, crop: tuple[float, float, float, float] | None, out_file: Path,
                      common_args: list[str], what: str, speed_factor: float = 1.0) -> Path:
    """Write the (cropped) passenger network of area ``name`` to ``out_file``.

    ``common_args`` are netconvert options shared with generated networks (seed, lefthand, ...);
    ``speed_factor`` multiplies every speed limit of the shipped network.
    """
    args = ["--sumo-net-file", str(osm_network_path(name)), "--keep-edges.by-vclass", "passenger",
            "--keep-edges.components", "1", "--remove-edges.isolated"]
    if speed_factor != 1.0:
        args += ["--speed.factor", f"{speed_factor:g}"]
    if crop is not None:
        args += ["--keep-edges.in-boundary", ",".join(f"{v:g}" for v in crop)]
    # Two passes over the source: the first finds the edges that survive the crop, the second crops
    # again and deletes their turnarounds. Deleting in a pass over the cropped file instead can break
    # the loaded traffic light programs (invalid link indices); deleting in the first pass fails on
    # edges the crop removes. Traffic light programs are rebuilt for the remaining connections (the
    # shipped ones index the deleted links).
    cropped = out_file.with_name(out_file.name + ".cropped.xml")
    run_sumo(sumo_binary("netconvert"), args + common_args + ["--output-file", str(cropped)],
             cwd=out_file.parent, what=f"{what} (crop)")
    deletions = out_file.with_name(out_file.name + ".turnarounds.con.xml")
    deletions.write_text(_turnaround_deletions(cropped))
    final = ["--connection-files", str(deletions), "--tls.rebuild", "--output-file", str(out_file)]
    run_sumo(sumo_binary("netconvert"), args + common_args + final, cwd=out_file.parent, what=what)
    return out_file


def _turnaround_deletions(net_file: Path) -> str:
    """A netconvert connection file deleting every turnaround whose junction has another way out."""
    import sumolib

    try:
        net = sumolib.net.readNet(str(net_file))
    except Exception as err:  # sumolib raises bare xml / attribute errors on malformed files
        raise SumoError(f"{net_file}: cannot read SUMO network ({type(err).__name__}: {err})") from err
    pairs = set()
    for edge in net.getEdges():
        for target, connections in edge.getOutgoing().items():
            if not any(c.getDirection() in ("t", "T") for c in connections):
                continue
            exits = [e for e in edge.getToNode().getOutgoing() if e is not target and e.allows("passenger")]
            if exits:
                pairs.add((edge.getID(), target.getID()))
    rows = "".join(f"  <delete from={quoteattr(a)} to={quoteattr(b)}/>\n" for a, b in sorted(pairs))
    return f"<connections>\n{rows}</connections>\n"
