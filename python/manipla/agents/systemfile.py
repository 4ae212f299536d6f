"""The system file's format: its JSON Schema and the field names before the units were in them.

A system file (YAML) lists the agents and, optionally, the simulated world
(manipla.sim.world) and the Zenoh settings (zenoh_settings). Units are in the
field names (docs/formats.md): seconds ``_s``, microseconds ``_us``, metres
``_m``, degrees ``_deg``, radians ``_rad``, kilograms ``_kg``. The names before
that convention (``cycle``, ``period``, ``yaw``, ``q0``, ...) are still read,
with a warning. A kernel's ``args`` are its factory's own parameters: the
file passes them through as they are. The schema is checked on load (after
the launcher's own checks, whose messages say more) and is the copy in
docs/schemas/agents-system.schema.json.
"""

from __future__ import annotations

from typing import Any

from ..core import InputError
from ..inputs.formats import EACH, Alias, check_schema, document_schema, rename_aliases

NAME_PATTERN = "^[A-Za-z0-9_][A-Za-z0-9_-]*$"  # names topics, log files and a command-line argument
ROLES = ("UI", "MP", "ECP", "EDP", "VSP")
# YAML reads 2e-3 (no dot) as a string: such a string is a number of seconds too
_NUMERIC_STRING = {"type": "string", "pattern": r"^\s*[+]?([0-9]+\.?[0-9]*|\.[0-9]+)([eE][-+]?[0-9]+)?\s*$"}


def _seconds(maximum: float | None = None, minimum: float | None = None, description: str = "") -> dict:
    number: dict[str, Any] = {"type": "number", "exclusiveMinimum": 0}
    if minimum is not None:
        number = {"type": "number", "minimum": minimum}
    if maximum is not None:
        number["maximum"] = maximum
    out: dict[str, Any] = {"anyOf": [number, _NUMERIC_STRING]}
    return {"description": description, **out} if description else out


_VEC3 = {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}
_POSITIVE3 = {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0}, "minItems": 3, "maxItems": 3}
_BOX: dict[str, Any] = {
    "type": "object",
    "additionalProperties": False,
    "required": ["name", "centre_m", "half_extents_m"],
    "properties": {"name": {"type": "string"}, "centre_m": _VEC3, "half_extents_m": _VEC3},
}
WORLD_SCHEMA: dict = {
    "type": "object",
    "additionalProperties": False,
    "description": "The simulated cell (one MuJoCo world); an arm is named after the EDP that drives it.",
    "properties": {
        "arms": {
            "type": "array",
            "items": {
                "type": "object",
                "additionalProperties": False,
                "required": ["name"],
                "properties": {
                    "name": {"type": "string"},
                    "robot": {"type": "string", "description": "a shipped model (default irp6_5dof)"},
                    "base_m": {**_VEC3, "description": "the base's position in the world"},
                    "yaw_deg": {"type": "number", "description": "the base's turn about the vertical"},
                    "q0_rad": {"type": "array", "items": {"type": "number"}, "description": "the first joints"},
                },
            },
        },
        "blocks": {"type": "array", "items": _BOX, "description": "fixed boxes"},
        "objects": {
            "type": "array",
            "description": "free, graspable boxes",
            "items": {
                **_BOX,
                "required": ["name", "centre_m", "half_extents_m", "mass_kg"],
                "properties": {**_BOX["properties"], "mass_kg": {"type": "number", "exclusiveMinimum": 0}},
            },
        },
        "camera": {
            "type": "object",
            "additionalProperties": False,
            "description": "where the scene's camera is and looks (both, or neither)",
            "properties": {"eye_m": _VEC3, "target_m": _VEC3},
        },
    },
}
_NAME = {"type": "string", "pattern": NAME_PATTERN}
AGENT_SCHEMA: dict = {
    "type": "object",
    "additionalProperties": False,
    "required": ["name", "role", "kernel"],
    "properties": {
        "name": _NAME,
        "role": {"enum": list(ROLES)},
        "kernel": {"type": "string", "pattern": "^[^:]+:[^:]+$", "description": "package.module:function"},
        "args": {"type": "object", "description": "the kernel factory's arguments, as it names them"},
        "period_s": _seconds(10.0, description="how often the agent ticks: a whole multiple of cycle_s"),
        "process": {**_NAME, "description": "the process group it runs in over Zenoh (default: its name)"},
        "startup_s": _seconds(600.0, description="how long it waits for the peers it watches to start"),
    },
}
ZENOH_SCHEMA: dict = {
    "type": "object",
    "additionalProperties": False,
    "properties": {
        "mode": {"enum": ["peer", "client"]},
        "listen": {"type": "array", "items": {"type": "string"}},
        "connect": {"type": "array", "items": {"type": "string"}},
        "prefix": {"type": "string", "minLength": 1},
        "tls": {
            "type": "object",
            "additionalProperties": False,
            "required": ["ca", "certificate", "key"],
            "properties": {
                "ca": {"type": "string"},
                "certificate": {"type": "string", "description": "a path with {group} in it"},
                "key": {"type": "string", "description": "a path with {group} in it"},
            },
        },
    },
}
SCHEMA: dict = {
    "type": "object",
    "additionalProperties": False,
    "required": ["agents"],
    "properties": {
        "agents": {"type": "array", "minItems": 1, "items": AGENT_SCHEMA},
        "cycle_s": _seconds(1.0, 1e-5, "the loop's cycle (default 0.001)"),
        "world": WORLD_SCHEMA,
        "zenoh": ZENOH_SCHEMA,
        "realtime_priority": {"type": "boolean"},
        "wake_latency_us": {"type": ["integer", "null"], "minimum": 0, "maximum": 2**31 - 1},
        "max_clock_skew_s": _seconds(60.0, description="how far ahead of a receiver's clock a stamp may be"),
        "time_scale": _seconds(100.0, description="seconds of the agents' clock per second of wall time"),
    },
}

# Names before the units were in them: still read, with a warning (docs/formats.md).
WORLD_ALIASES = (
    *(
        Alias(("world", "arms", EACH), old, new)
        for old, new in (("base", "base_m"), ("yaw", "yaw_deg"), ("q0", "q0_rad"))
    ),
    *(
        Alias(("world", boxes, EACH), old, f"{old}_{unit}")
        for boxes in ("blocks", "objects")
        for old, unit in (("centre", "m"), ("half_extents", "m"), ("mass", "kg"))
    ),
    Alias(("world", "camera"), "eye", "eye_m"),
    Alias(("world", "camera"), "target", "target_m"),
)
ALIASES = (
    Alias((), "cycle", "cycle_s"),
    Alias((), "max_clock_skew", "max_clock_skew_s"),
    Alias(("agents", EACH), "period", "period_s"),
    Alias(("agents", EACH), "startup", "startup_s"),
    *WORLD_ALIASES,
)


class SystemFileError(InputError):
    """A system file that cannot be used: the message names the field (agents[2].period_s: ...)."""


def normalise(data: Any, source: str = "the system") -> Any:
    """`data` (a copy) with the deprecated field names replaced by the new ones, and a warning."""
    return rename_aliases(data, ALIASES, SystemFileError, source)


def normalise_world(spec: Any, error=SystemFileError, source: str = "the world section") -> Any:
    """A world section (a copy) with the deprecated field names replaced."""
    if not isinstance(spec, dict):
        return spec
    return rename_aliases({"world": spec}, WORLD_ALIASES, error, source)["world"]


ARM_KEYS = set(WORLD_SCHEMA["properties"]["arms"]["items"]["properties"])
BOX_KEYS = set(WORLD_SCHEMA["properties"]["objects"]["items"]["properties"])


def _numbers(value, length: int, where: str, error: type[InputError]) -> list[float]:
    if (
        not isinstance(value, (list, tuple))
        or len(value) != length
        or not all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    ):
        raise error(f"{where}: expected a list of {length} numbers, got {value!r}")
    return [float(v) for v in value]


def _entries(spec: dict, key: str, allowed: set[str], error: type[InputError]) -> list[dict]:
    entries = spec.get(key, [])
    if not isinstance(entries, list):
        raise error(f"world.{key}: expected a list, got {type(entries).__name__}")
    for i, entry in enumerate(entries):
        if not isinstance(entry, dict) or "name" not in entry:
            raise error(f"world.{key}[{i}]: expected a mapping with a 'name'")
        unknown = set(entry) - allowed
        if unknown:
            raise error(
                f"world.{key}[{i}]: unknown field(s) {sorted(unknown)} in {entry['name']!r}; allowed: {sorted(allowed)}"
            )
    return entries


def check_world(spec, error: type[InputError] = SystemFileError) -> None:
    """Raise `error("world.<field>: <reason>")` where a world section (new field names) cannot be
    built: the load of a system file checks it so, without building it (nor importing MuJoCo)."""
    if not isinstance(spec, dict):
        raise error(f"world: expected a mapping (arms, blocks, objects, camera), got {type(spec).__name__}")
    unknown = set(spec) - {"arms", "blocks", "objects", "camera"}
    if unknown:
        raise error(f"world: unknown field(s) {sorted(unknown)}; allowed: arms, blocks, objects, camera")
    for i, a in enumerate(_entries(spec, "arms", ARM_KEYS, error)):
        _numbers(a.get("base_m", [0, 0, 0]), 3, f"world.arms[{i}].base_m", error)
    for key in ("blocks", "objects"):
        for i, entry in enumerate(_entries(spec, key, BOX_KEYS, error)):
            where = f"world.{key}[{i}]"
            _numbers(entry.get("centre_m"), 3, f"{where}.centre_m", error)
            _numbers(entry.get("half_extents_m"), 3, f"{where}.half_extents_m", error)
            if key == "objects" and "mass_kg" not in entry:
                raise error(f"{where}: an object needs a mass (mass_kg)")
            if key == "blocks" and "mass_kg" in entry:
                raise error(f"{where}.mass_kg: a block is fixed and takes no mass (make it an object)")
    camera = spec.get("camera") or {}
    if camera:
        _numbers(camera.get("eye_m"), 3, "world.camera.eye_m", error)
        _numbers(camera.get("target_m"), 3, "world.camera.target_m", error)
    check_schema({"world": spec}, {"type": "object", "properties": {"world": WORLD_SCHEMA}}, error)


def block_fields(block: dict) -> dict:
    """A kernel's `block` argument (the kernel's own names, centre and half_extents, or the world's
    centre_m and half_extents_m) as the fields of a world's block."""
    return {{"centre": "centre_m", "half_extents": "half_extents_m"}.get(k, k): v for k, v in block.items()}


def schema_document() -> dict:
    """The system format's JSON Schema as a stand-alone document (docs/schemas/agents-system.schema.json)."""
    return document_schema(
        SCHEMA,
        "manipla agents system",
        "The agents (UI, MP, ECP, EDP, VSP), their kernels and periods, the simulated world and the Zenoh "
        "settings (manipla agents run). Units are in the field names: _s seconds, _us microseconds, "
        "_m metres, _deg degrees, _rad radians, _kg kilograms.",
    )
