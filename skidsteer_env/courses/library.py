"""The course registry: the built-in courses of ``assets/courses`` and user course files.

Built-in ids are :data:`COURSE_IDS`; each is a YAML file synthesised by
``skidsteer_env.courses.synthesis`` (see that module and each file's ``notes`` for what is
assumed). ``load_course`` also takes the path of a user course file with the same schema
(``skidsteer_env.config.course``; a malformed file raises ConfigError naming the file and key)
and a procedural course id, ``procedural:SEED:DIFFICULTY[:LENGTH_M]``
(:func:`skidsteer_env.courses.procedural.parse_procedural_id`).
"""

from __future__ import annotations

import os
from pathlib import Path

from skidsteer_env.config.course import load_course_config
from skidsteer_env.courses.course import Course
from skidsteer_env.errors import ConfigError
from skidsteer_env.io import asset_path

COURSE_IDS: tuple[str, ...] = (
    "churchville-b",
    "perryman-a",
    "perryman-3",
    "perryman-1-outer",
    "munson",
    "combination",
    "flat",
)
PROCEDURAL_PREFIX = "procedural:"


def course_file(course_id: str) -> Path:
    """Path of a built-in course file ``assets/courses/<id>.yaml``."""
    return asset_path("courses", f"{course_id}.yaml")


def course_path(id_or_path: str | os.PathLike) -> Path:
    """Resolve a built-in id (``_`` may stand for ``-``) or a YAML path to the course file."""
    text = os.fspath(id_or_path)
    for candidate in (text, text.replace("_", "-")):
        if candidate in COURSE_IDS:
            return course_file(candidate)
    path = Path(text)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    raise ConfigError(
        text,
        "course",
        "no such course",
        ", ".join(COURSE_IDS) + ", a YAML path or procedural:SEED:DIFFICULTY[:LENGTH_M]",
    )


def load_course(id_or_path: str | os.PathLike, grid_spacing_m: float | None = None) -> Course:
    """A course by built-in id or from a course YAML file (validated; terrain built lazily).

    ``grid_spacing_m`` overrides the file's height-grid spacing (coarse grids for quick checks).
    """
    text = os.fspath(id_or_path)
    if text.startswith(PROCEDURAL_PREFIX):
        from skidsteer_env.courses.procedural import parse_procedural_id, random_course

        seed, difficulty, length = parse_procedural_id(text)
        return random_course(seed, difficulty, length, grid_spacing_m=grid_spacing_m)
    return Course.from_file(course_path(id_or_path), grid_spacing_m=grid_spacing_m)


def list_courses() -> list[dict]:
    """One summary per built-in course: id, name, length_m, default_speed_m_s, soils, closed
    (for ``skidsteer courses --json``)."""
    out = []
    for cid in COURSE_IDS:
        path = course_file(cid)
        course = Course(load_course_config(path), path.parent, source=str(path))
        out.append(
            {
                "id": cid,
                "name": course.name,
                "length_m": round(course.length_m, 1),
                "default_speed_m_s": course.default_speed,
                "soils": course.soils,
                "closed": course.closed,
            }
        )
    return out
