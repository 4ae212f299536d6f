"""The JSON Schemas (draft 2020-12) of manipla's input file formats, as the loaders use them.

``manipla schema`` lists the formats, ``manipla schema FORMAT`` prints one and
``manipla schema --write docs/schemas`` writes them all as
``<format>.schema.json`` (the copies in docs/, which a test keeps equal to
these). The conventions every format follows (units in the field names, old
names read with a warning, errors as ``<dotted.field>: <reason>``) are in
docs/formats.md.
"""

from __future__ import annotations

import importlib
import json
from pathlib import Path
from typing import Any

# format -> (module, function returning the stand-alone schema document, what the files describe)
FORMATS: dict[str, tuple[str, str, str]] = {
    "agents-system": ("manipla.agents.systemfile", "schema_document", "an agents system (manipla agents run)"),
    "chain-scene": ("manipla.chain.scene", "schema_document", "a closed-chain scene (manipla chain plan)"),
    "fixture-workpiece": ("manipla.schemas", "_fixture_document", "a fixture workpiece (manipla fixture plan)"),
    "rubik-cell": ("manipla.rubik.cell", "schema_document", "a dual-arm Rubik cell (manipla rubik --cell)"),
}


def _fixture_document() -> dict[str, Any]:
    from .fixture.schema import WORKPIECE_SCHEMA
    from .inputs.formats import document_schema

    return document_schema(
        WORKPIECE_SCHEMA,
        "manipla fixture workpiece",
        "A tool path, its operation and the reconfigurable fixture that supports it (manipla fixture plan). "
        "Every number with a unit carries it in its name (_mm, _mm_per_s, _s, _rad, _rad_per_s, _deg, ...); "
        "the unsuffixed names of earlier files are read as deprecated aliases.",
    )


def schema(name: str) -> dict[str, Any]:
    """The JSON Schema of format `name` (one of FORMATS)."""
    if name not in FORMATS:
        raise ValueError(f"FORMAT: {name!r} is not one of {', '.join(FORMATS)}")
    module, function, _ = FORMATS[name]
    document: dict[str, Any] = getattr(importlib.import_module(module), function)()
    return document


def text(name: str) -> str:
    """The schema of format `name` as the JSON text docs/schemas/<name>.schema.json holds."""
    return json.dumps(schema(name), indent=2, ensure_ascii=False) + "\n"


def write(folder: str | Path) -> list[Path]:
    """Write every format's schema to `folder`/<format>.schema.json; the paths written."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for name in FORMATS:
        path = folder / f"{name}.schema.json"
        path.write_text(text(name), encoding="utf-8")
        paths.append(path)
    return paths
