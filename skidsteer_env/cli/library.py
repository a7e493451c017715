"""``skidsteer courses``, ``terrains``, ``effects``: the libraries a run draws on, as tables or
JSON."""

from __future__ import annotations

import argparse
import json

from skidsteer_env.cli.common import add_json


def add(sub: argparse._SubParsersAction) -> None:
    """Register ``courses``, ``terrains`` and ``effects``."""
    for name, text, handler in (
        ("courses", "the course library", _courses),
        ("terrains", "the soil library, with parameters and sources", _terrains),
        ("effects", "the optional effects a vehicle can switch on", _effects),
    ):
        p = sub.add_parser(name, help=text)
        add_json(p, f"print the {name} as JSON")
        p.set_defaults(handler=handler)


def _courses(args: argparse.Namespace) -> int:
    from skidsteer_env.courses import list_courses

    courses = list_courses()
    if args.json:
        print(json.dumps(courses, indent=1))
        return 0
    print(f"{'id':18s} {'length m':>9s} {'speed m/s':>9s}  soils")
    for c in courses:
        soils = ", ".join(c["soils"])
        print(f"{c['id']:18s} {c['length_m']:9.0f} {c['default_speed_m_s']:9.1f}  {soils}")
    return 0


def _terrains(args: argparse.Namespace) -> int:
    from skidsteer_env.terrain.soils import load_soils

    soils = load_soils()
    if args.json:
        print(json.dumps({n: s.model_dump(mode="json") for n, s in soils.items()}, indent=1))
        return 0
    columns = (  # (title, attribute, format); numbers right-aligned under their titles
        ("n", "n", ".2f"), ("k_c", "k_c", ".0f"), ("k_phi", "k_phi", ".0f"), ("c Pa", "c", ".0f"),
        ("phi deg", "phi_deg", ".1f"), ("K m", "K", ".3f"), ("mu", "friction", ".2f"),
        ("f_r", "rolling_resistance", ".3f"),
    )  # fmt: skip
    cells = {
        name: [format(v, fmt) if (v := getattr(s, attr)) is not None else "-"
               for _, attr, fmt in columns]
        for name, s in soils.items()
    }  # fmt: skip
    widths = [
        max(len(title), *(len(row[k]) for row in cells.values()))
        for k, (title, _, _) in enumerate(columns)
    ]
    name_w = max(len("soil"), *map(len, soils))
    kind_w = max(len("kind"), *(len(s.kind) for s in soils.values()))
    titles = " ".join(t.rjust(w) for (t, _, _), w in zip(columns, widths, strict=True))
    print(f"{'soil':{name_w}s} {'kind':{kind_w}s} {titles}")
    for name, s in soils.items():
        row = " ".join(c.rjust(w) for c, w in zip(cells[name], widths, strict=True))
        print(f"{name:{name_w}s} {s.kind:{kind_w}s} {row}")
    print("sources: assets/soils.yaml (skidsteer terrains --json for every field)")
    return 0


def _effects(args: argparse.Namespace) -> int:
    from skidsteer_env.effects import describe

    effects = describe()
    if args.json:
        print(json.dumps(effects, indent=1))
        return 0
    for effect_id, e in effects.items():
        print(f"{effect_id}: {e['description']}")
        for name, p in e["parameters"].items():
            lo, hi = p["bounds"]
            print(f"    {name:24s} {p['default']:>10g} {p['unit']:10s} [{lo:g}, {hi:g}]")
    print("switch on: --set effects.<id>.<parameter>=VALUE, or effects: in the vehicle YAML")
    return 0
