"""What every input file format shares: field names, old names, the schema check, the error style.

The convention, for every format (docs/formats.md):

* **Units in the name.** A number that has a unit ends its name with it:
  ``_m``, ``_mm``, ``_deg``, ``_rad``, ``_s``, ``_us``, ``_kg``, ``_Nm``, ... A
  name without a suffix is a count, a ratio, a weight or a direction.
* **Old names still read.** A field renamed to carry its unit keeps its old
  name as a deprecated alias: the file loads the same, and one warning (the
  ``logging`` module, logger ``manipla.inputs``) lists the names to change.
* **One error style.** A bad input raises an InputError whose message is
  ``<dotted.field>: <reason>`` (``arms[0].base.xyz_m: [1, 2] is too short``);
  the command line prints ``error: <message>`` and exits with status 2.
* **A JSON Schema (draft 2020-12) per format**, data in the code, checked on
  load, printed by ``manipla schema FORMAT`` and copied to docs/schemas/.
"""

from __future__ import annotations

import copy
import logging
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..core import InputError
from .numbers import first_non_finite

log = logging.getLogger(__name__)

DRAFT = "https://json-schema.org/draft/2020-12/schema"
EACH = "*"  # in an alias's place: every item of a list


def field_name(parts: Sequence[Any]) -> str:
    """The dotted name of a place in a document: ("arms", 0, "base") -> "arms[0].base"."""
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out or "(top level)"


def _slash_to_parts(path: str) -> list[Any]:
    return [int(p) if p.isdigit() else p for p in path.split("/")] if path and path != "(top level)" else []


@dataclass(frozen=True)
class Alias:
    """`old` is the deprecated name of `new` in every mapping at `place` (keys, or EACH for every
    item of a list): Alias(("arms", EACH, "base"), "xyz", "xyz_m")."""

    place: tuple[str, ...]
    old: str
    new: str


def _mappings(data: Any, place: Sequence[str], at: list[Any]) -> Iterator[tuple[list[Any], dict[str, Any]]]:
    if not place:
        if isinstance(data, dict):
            yield at, data
        return
    head, rest = place[0], place[1:]
    if head == EACH:
        if isinstance(data, list):
            for i, item in enumerate(data):
                yield from _mappings(item, rest, [*at, i])
    elif isinstance(data, dict) and head in data:
        yield from _mappings(data[head], rest, [*at, head])


def rename_aliases(
    data: Any, aliases: Sequence[Alias], error: Callable[[str], InputError], source: str = "the file"
) -> Any:
    """A copy of `data` with every deprecated name replaced by its new one, in place (the order of
    the keys kept); one warning lists them. Both names in one mapping is an error."""
    if not isinstance(data, dict):
        return data
    data = copy.deepcopy(data)
    renamed = []
    for alias in aliases:
        places = []
        for at, mapping in list(_mappings(data, alias.place, [])):
            if alias.old not in mapping:
                continue
            if alias.new in mapping:
                raise error(
                    f"{field_name([*at, alias.old])}: give {alias.new!r} or its deprecated name {alias.old!r}, not both"
                )
            items = [(alias.new if k == alias.old else k, v) for k, v in mapping.items()]
            mapping.clear()
            mapping.update(items)
            places.append(field_name([*at, alias.old]))
        if places:
            more = f" (and {len(places) - 1} more)" if len(places) > 1 else ""
            renamed.append(f"{places[0]} -> {alias.new}{more}")
    if renamed:
        log.warning(
            "%s uses deprecated field names (read as the new ones; units are now in the names): %s",
            source,
            ", ".join(renamed),
        )
    return data


def check_schema(data: Any, schema: dict[str, Any], error: Callable[[str], InputError]) -> None:
    """Raise `error("<dotted.field>: <reason>")` for the first non-finite number, else for the
    most relevant way `data` breaks `schema` (JSON Schema draft 2020-12)."""
    import jsonschema

    bad = first_non_finite(data)
    if bad is not None:
        raise error(f"{field_name(_slash_to_parts(bad[0]))}: {bad[1]} is not a finite number")
    validator = jsonschema.Draft202012Validator(schema)
    found = jsonschema.exceptions.best_match(validator.iter_errors(data))
    if found is not None:
        raise error(f"{field_name(list(found.absolute_path))}: {found.message}")


def read_document(path: str | Path, error: Callable[[str], InputError], what: str = "file") -> Any:
    """The YAML (or JSON, which YAML reads too) document in `path`; every failure names the file."""
    import yaml

    path = Path(path)
    if not path.is_file():
        raise error(f"{path}: {what} not found" if not path.exists() else f"{path}: not a {what}")
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        raise error(f"{path.name}: not a text file (UTF-8)") from None
    except OSError as exc:
        raise error(f"{path}: {exc.strerror or exc}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"{path.name}:{mark.line + 1}:{mark.column + 1}" if mark is not None else path.name
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise error(f"{where}: not valid YAML/JSON ({problem})") from None


def document_schema(schema: dict[str, Any], title: str, description: str) -> dict[str, Any]:
    """`schema` as a stand-alone document: the draft, a title and a description first."""
    return {"$schema": DRAFT, "title": title, "description": description, **schema}
