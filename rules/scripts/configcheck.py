"""Resolve a preset of config.yaml and validate it, with errors that name the key and its range.

    python rules/scripts/configcheck.py [--config config.yaml] [--preset tiny]   # exit 1 + message if invalid

The workflow (rules/common.smk) calls :func:`resolve` before building any job, then
snakemake's own ``validate`` (which fills the schema's defaults).  Rules:

* ``presets.paper`` is complete; any other preset is deep-merged on top of it
  (mappings merge key by key; lists and scalars replace);
* the merged preset must satisfy ``rules/schemas/config.schema.yaml``; the first violations
  are reported as ``config key presets.<p>.<path> = <value>: <problem>; allowed: <range>``;
* a number must be finite everywhere (``.nan``/``.inf`` pass JSON-schema bounds, so they are refused
  first, naming the key);
* cross-key checks the schema cannot express (damping below critical, dump interval not
  longer than the sampled window) are reported the same way;
* every value that reaches a deck as ``-var NAME VALUE`` must be declared by the deck and be of
  the variable's kind (``inputs/deckvars.py``: integer, number, boolean, word), named by its key;
* a config file that is not valid YAML is reported with its file, line and column.
"""

from __future__ import annotations

import argparse
import copy
import math
import sys
from pathlib import Path

import jsonschema
import yaml

from inputs.physics import critical_gamma, index_defaults  # reads inputs/common/physics.in

HERE = Path(__file__).resolve().parent

SCHEMA_PATH = HERE.parent / "schemas" / "config.schema.yaml"
INPUTS_DIR = HERE.parents[1] / "inputs"
BASE_PRESET = "paper"


class ConfigError(ValueError):
    """The configuration is invalid; the message names the key and the allowed range."""


def load_config(*paths) -> dict:
    """The YAML config files ``paths`` deep-merged in order (as snakemake's --configfile does).
    Raises ConfigError naming the file, line and column of a syntax error, or an unreadable file."""
    config: dict = {}
    for path in paths:
        try:
            text = Path(path).read_text()
        except OSError as exc:
            raise ConfigError(f"{path}: cannot read the config file ({exc.strerror or exc})") from None
        try:
            data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None) or getattr(exc, "context_mark", None)
            where = f"{path}:{mark.line + 1}:{mark.column + 1}" if mark is not None else str(path)
            what = " ".join(str(x) for x in (getattr(exc, "context", None), getattr(exc, "problem", None)) if x)
            raise ConfigError(f"{where}: not valid YAML ({what or exc})") from None
        if data is None:
            data = {}
        if not isinstance(data, dict):
            raise ConfigError(f"{path}: the config must be a mapping of keys, found {type(data).__name__}")
        config = deep_merge(config, data)
    return config


def _finite_number(checker, instance) -> bool:
    """JSON-schema type 'number' for this config: a finite int or float (not bool, NaN or inf)."""
    return jsonschema.Draft202012Validator.TYPE_CHECKER.is_type(instance, "number") and math.isfinite(instance)


Validator = jsonschema.validators.extend(
    jsonschema.Draft202012Validator,
    type_checker=jsonschema.Draft202012Validator.TYPE_CHECKER.redefine("number", _finite_number),
)


def nonfinite_keys(tree, path=()) -> list[tuple[str, float]]:
    """(dotted key, value) of every NaN or infinite number anywhere in ``tree``."""
    out = []
    if isinstance(tree, dict):
        for k, v in tree.items():
            out += nonfinite_keys(v, path + (str(k),))
    elif isinstance(tree, list):
        for k, v in enumerate(tree):
            out += nonfinite_keys(v, path + (str(k),))
    elif isinstance(tree, float) and not math.isfinite(tree):
        out.append((".".join(path), tree))
    return out


def deep_merge(base: dict, override: dict) -> dict:
    """Return ``base`` updated by ``override``: dicts merge recursively, anything else replaces."""
    out = copy.deepcopy(base)
    for key, value in (override or {}).items():
        if isinstance(value, dict) and isinstance(out.get(key), dict):
            out[key] = deep_merge(out[key], value)
        else:
            out[key] = copy.deepcopy(value)
    return out


def load_schema() -> dict:
    return yaml.safe_load(SCHEMA_PATH.read_text())


def _get(tree, path):
    for p in path:
        if isinstance(tree, list) and str(p).isdigit() and int(p) < len(tree):
            tree = tree[int(p)]
        elif isinstance(tree, dict) and p in tree:
            tree = tree[p]
        else:
            return None, False
    return tree, True


def _allowed(sub: dict) -> str:
    """Human-readable allowed range of one (sub)schema."""
    parts = []
    if "enum" in sub:
        parts.append("one of " + ", ".join(map(str, sub["enum"])))
    if "const" in sub:
        parts.append(f"exactly {sub['const']}")
    lo = (
        ("> " + str(sub["exclusiveMinimum"]))
        if "exclusiveMinimum" in sub
        else ((">= " + str(sub["minimum"])) if "minimum" in sub else None)
    )
    hi = (
        ("< " + str(sub["exclusiveMaximum"]))
        if "exclusiveMaximum" in sub
        else (("<= " + str(sub["maximum"])) if "maximum" in sub else None)
    )
    if lo or hi:
        parts.append(" and ".join(x for x in (lo, hi) if x))
    if "type" in sub and not parts:
        parts.append(f"a value of type {sub['type']}")
    if "properties" in sub and sub.get("additionalProperties") is False:
        parts.append("keys " + ", ".join(sub["properties"]))
    if "pattern" in sub:
        parts.append(f"matching {sub['pattern']}")
    return "; ".join(parts) or "see rules/schemas/config.schema.yaml"


def _format(err: jsonschema.ValidationError, preset: str, raw_preset: dict) -> str:
    path = [str(p) for p in err.absolute_path]
    if err.validator == "additionalProperties":
        extra = sorted(set(err.instance) - set(err.schema.get("properties", {})))
        path = path + [extra[0]] if extra else path
        _, in_preset = _get(raw_preset, path)
        owner = preset if in_preset else BASE_PRESET
        return (
            f"config key presets.{owner}.{'.'.join(path)} is unknown; allowed keys here: "
            f"{', '.join(err.schema.get('properties', {}))}"
        )
    _, in_preset = _get(raw_preset, path)
    owner = preset if in_preset else BASE_PRESET
    key = f"presets.{owner}." + ".".join(path) if path else f"presets.{owner}"
    desc = err.schema.get("description", "")
    msg = f"config key {key} = {err.instance!r}: {err.message}; allowed: {_allowed(err.schema)}"
    if desc:
        msg += f"  [{' '.join(desc.split())}]"
    if isinstance(err.instance, str) and err.validator == "type":
        try:
            float(err.instance)
            msg += (
                " (YAML reads 1e6 as text: write 1.0e+6; snakemake --config passes nested values"
                " as text: put nested overrides in a file and use --configfile FILE)"
            )
        except ValueError:
            pass
    return msg


def _cross_checks(cfg: dict) -> list[tuple[str, str]]:
    """Checks across keys: (key, message) pairs."""
    problems = []
    ph = cfg.get("physics", {})
    defaults = index_defaults()
    kn, gn = ph.get("kn_hat", defaults["kn_hat"]), ph.get("gn_hat", defaults["gn_hat"])
    if isinstance(kn, (int, float)) and isinstance(gn, (int, float)) and gn >= critical_gamma(kn):
        problems.append(
            (
                "physics.gn_hat",
                f"= {gn}: at or above critical damping 2 sqrt(2 k_n m) = "
                f"{critical_gamma(kn):.4g} for kn_hat = {kn} (t_c undefined); allowed: "
                f"0 <= gn_hat < {critical_gamma(kn):.4g}",
            )
        )
    scenes = cfg.get("scenes", {})
    cases = cfg.get("cases") or {}
    fidelity = cfg.get("fidelity") or {}
    levers = fidelity.get("levers") or {}
    matrix = [("cases", n, c) for n, c in cases.items()] + [("fidelity.levers", n, c) for n, c in levers.items()]
    engines = cfg.get("engines") or ["liggghts", "lammps"]
    for where_case, name, case in matrix:
        if not isinstance(case, dict) or case.get("scene") not in scenes:
            continue
        overrides = case.get("vars") or {}
        merged = {**scenes.get(case["scene"], {}), **overrides}
        de, ns = merged.get("dump_every"), merged.get("steps_sample")
        if isinstance(de, int) and isinstance(ns, int) and de > ns:
            where = (
                f"{where_case}.{name}.vars"
                if "dump_every" in overrides or "steps_sample" in overrides
                else f"scenes.{case['scene']}"
            )
            problems.append(
                (
                    f"{where}.dump_every",
                    f"= {de}: longer than steps_sample = {ns}, no snapshot would be written; "
                    f"allowed: 1 <= dump_every <= steps_sample",
                )
            )
        own = case.get("engines")
        if own is not None and not set(own) & set(engines):
            problems.append(
                (
                    f"{where_case}.{name}.engines",
                    f"= {own}: none of the preset's engines {engines}; the case would never run; "
                    f"allowed: a subset of engines",
                )
            )
    conventions = (cfg.get("analysis") or {}).get("conventions") or {}
    main = (cfg.get("analysis") or {}).get("convention", "symmetric")
    if main not in conventions:
        problems.append(
            (
                "analysis.convention",
                f"= {main!r}: not a key of analysis.conventions; allowed: one of {', '.join(conventions)}",
            )
        )
    elif conventions[main].get("pile_phi") is not None or conventions[main].get("scenes"):
        problems.append(
            (
                "analysis.convention",
                f"= {main!r}: the main convention must apply to every scene "
                f"(no pile_phi, no scenes); allowed: a convention without them",
            )
        )
    if main in conventions and fidelity.get("conventions") and main not in fidelity["conventions"]:
        problems.append(
            (
                "fidelity.conventions",
                f"= {fidelity['conventions']}: lacks the main convention "
                f"analysis.convention = {main!r}; allowed: a list that holds it",
            )
        )
    for key in ("conventions", "lever_conventions"):
        for k, name in enumerate(fidelity.get(key) or []):
            if name not in conventions:
                problems.append(
                    (
                        f"fidelity.{key}.{k}",
                        f"= {name!r}: not a key of analysis.conventions; allowed: one of {', '.join(conventions)}",
                    )
                )
    for name, conv in conventions.items():
        if (
            isinstance(conv, dict)
            and conv.get("pile_phi") is not None
            and set(conv.get("scenes") or ["shear"]) - {"hopper"}
        ):
            problems.append(
                (
                    f"analysis.conventions.{name}.scenes",
                    f"= {conv.get('scenes')}: pile_phi needs a static hopper's funnel; allowed: [hopper]",
                )
            )
    for name, lever in levers.items():
        if not isinstance(lever, dict):
            continue
        if name in cases:
            problems.append((f"fidelity.levers.{name}", "is also a key of cases; allowed: a name no case has"))
        base = lever.get("base")
        if base not in cases:
            problems.append(
                (f"fidelity.levers.{name}.base", f"= {base!r}: not a key of cases; allowed: one of {', '.join(cases)}")
            )
        elif cases[base].get("scene") != lever.get("scene"):
            problems.append(
                (
                    f"fidelity.levers.{name}.scene",
                    f"= {lever.get('scene')!r}: its base case {base} "
                    f"is a {cases[base].get('scene')} case; allowed: {cases[base].get('scene')}",
                )
            )
    return problems


def _deref(sub: dict, root: dict) -> dict:
    """A property's schema with a local ``$ref`` expanded (the property's own keys win)."""
    if "$ref" not in sub:
        return sub
    target = root
    for part in sub["$ref"].lstrip("#/").split("/"):
        target = target[part]
    return {**_deref(target, root), **{k: v for k, v in sub.items() if k != "$ref"}}


def fill_defaults(instance: dict, node: dict, root: dict) -> dict:
    """Fill the schema's defaults into ``instance`` (in place), recursing into sub-objects.

    Case overrides (``cases.*.vars``) are not filled: a missing key there means "the scene's value".
    """
    for key, sub in node.get("properties", {}).items():
        sub = _deref(sub, root)
        if key not in instance and "default" in sub:
            instance[key] = copy.deepcopy(sub["default"])
        if isinstance(instance.get(key), dict) and "properties" in sub:
            fill_defaults(instance[key], sub, root)
    return instance


def resolve(config: dict, preset: str | None = None, defaults: bool = True, inputs_dir=INPUTS_DIR) -> dict:
    """The merged, validated preset, with the schema's defaults filled in.  Raises ConfigError.
    ``inputs_dir``: the decks every deck variable is checked against (None: no deck check)."""
    preset = preset or config.get("preset", BASE_PRESET)
    presets = config.get("presets")
    if not isinstance(presets, dict) or BASE_PRESET not in presets:
        raise ConfigError(f"config key presets must be a mapping with at least the '{BASE_PRESET}' preset")
    if preset not in presets:
        raise ConfigError(f"config key preset = {preset!r}: unknown preset; allowed: one of {', '.join(presets)}")
    raw = presets[preset] or {}
    if not isinstance(raw, dict) or not isinstance(presets[BASE_PRESET] or {}, dict):
        raise ConfigError(f"config key presets.{preset} must be a mapping of keys")
    cfg = presets[BASE_PRESET] if preset == BASE_PRESET else deep_merge(presets[BASE_PRESET], raw)
    cfg = copy.deepcopy(cfg)
    schema = load_schema()
    messages = []
    for key, value in nonfinite_keys(cfg):
        _, in_preset = _get(raw, key.split("."))
        messages.append(
            f"config key presets.{preset if in_preset else BASE_PRESET}.{key} = {value}: "
            f"not a finite number; allowed: a finite value within the key's range "
            f"(rules/schemas/config.schema.yaml)"
        )
    if messages:
        raise ConfigError(f"invalid configuration (preset {preset!r}):\n  " + "\n  ".join(messages))
    validator = Validator(schema)
    errors = sorted(validator.iter_errors(cfg), key=lambda e: list(map(str, e.absolute_path)))
    for err in errors:
        # an error inside if/then/allOf is reported through its deepest cause
        leaves = [err]
        while leaves and leaves[0].context:
            leaves = sorted(leaves[0].context, key=lambda e: len(e.absolute_path), reverse=True)
        messages.append(_format(leaves[0], preset, raw))
    if not messages:
        for key, problem in _cross_checks(fill_defaults(copy.deepcopy(cfg), schema, schema)):
            _, in_preset = _get(raw, key.split("."))
            messages.append(f"config key presets.{preset if in_preset else BASE_PRESET}.{key} {problem}")
    if not messages and inputs_dir is not None:
        from rules.scripts import workflow_lib  # noqa: PLC0415  (lazy: only the deck check needs it)

        for key, problem in workflow_lib.deck_variable_problems(
            fill_defaults(copy.deepcopy(cfg), schema, schema), inputs_dir
        ):
            _, in_preset = _get(raw, key.split(" ")[0].split("."))
            messages.append(f"config key presets.{preset if in_preset else BASE_PRESET}.{key} {problem}")
    if messages:
        raise ConfigError(f"invalid configuration (preset {preset!r}):\n  " + "\n  ".join(dict.fromkeys(messages)))
    return fill_defaults(cfg, schema, schema) if defaults else cfg


def speed_accuracy_config(config: dict) -> dict:
    """The top-level ``speed_accuracy:`` section of ``config`` (absent: {}) with the defaults of the
    schema's ``$defs/speed_accuracy`` filled in; ConfigError naming ``speed_accuracy.<key>`` and its
    range when a value is out of it.  The one set of defaults of rule speed_accuracy and of
    benchmarks/speed_accuracy.py's command line."""
    section = copy.deepcopy(config.get("speed_accuracy") or {})
    schema = load_schema()
    node = schema["$defs"]["speed_accuracy"]
    if not isinstance(section, dict):
        raise ConfigError(f"config key speed_accuracy = {section!r}: must be a mapping of keys")
    messages = [
        f"config key speed_accuracy.{key} = {value}: not a finite number" for key, value in nonfinite_keys(section)
    ]
    for err in sorted(Validator(node).iter_errors(section), key=lambda e: list(map(str, e.absolute_path))):
        path = ".".join(["speed_accuracy", *map(str, err.absolute_path)])
        messages.append(f"config key {path} = {err.instance!r}: {err.message}; allowed: {_allowed(err.schema)}")
    if messages:
        raise ConfigError("invalid configuration:\n  " + "\n  ".join(messages))
    return fill_defaults(section, node, schema)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="validate one preset of config.yaml")
    ap.add_argument(
        "--config",
        type=Path,
        nargs="+",
        default=[HERE.parents[1] / "config.yaml"],
        help="config files, merged in order (as snakemake --configfile A B)",
    )
    ap.add_argument("--preset", default=None)
    ap.add_argument("--results-dir", action="store_true", help="print only the preset's results_dir")
    args = ap.parse_args(argv)
    try:
        config = load_config(*args.config)
        cfg = resolve(config, args.preset)
    except ConfigError as exc:
        print(exc, file=sys.stderr)
        return 1
    if args.results_dir:
        print(cfg["results_dir"])
    else:
        print(
            f"{' + '.join(map(str, args.config))}: preset {args.preset or config.get('preset', BASE_PRESET)!r} is valid; "
            f"outputs in {cfg['results_dir']}/"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
