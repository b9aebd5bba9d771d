"""The deck variables: what each LAMMPS / LIGGGHTS deck declares and the kind of value it takes.

Every deck parameter is declared once as ``variable NAME index DEFAULT  # comment [unit]``
(in the deck or in a repository file it includes).  Its **kind** is the one place that says
which values ``-var NAME VALUE`` may carry:

* ``integer``  -- ``[+-]digits`` (counts, steps, seeds, 0/1 switches);
* ``number``   -- a finite decimal or exponent literal (``0.82``, ``8.23e-6``, ``45``);
* ``boolean``  -- ``true false True False yes no 1 0`` (what the decks' ``if`` tests read);
* ``word``     -- a name, ``[A-Za-z_][A-Za-z0-9_]*`` (e.g. ``seed_style random``).

The kind is inferred from the default's form (``5000`` integer, ``60.0`` number, ``false``
boolean, ``random`` word) unless the comment states it with ``{kind}`` (e.g.
``variable x index 1  # ... [d_p] {number}``).  None of these can hold a blank, a quote, ``$``,
``;`` or any other character a shell or the engines' ``$(...)``/``${...}`` substitution
would act on, so a checked value stays one plain token wherever a deck puts it.  The
launcher (``inputs/run.py``) and the workflow's config check (``rules/scripts/configcheck.py``)
both refuse a value of the wrong kind, and a name the deck does not declare, before a run starts.

Standard library only (imported by the launcher and by the workflow).
"""

from __future__ import annotations

import difflib
import os
import re
from dataclasses import dataclass
from pathlib import Path

KINDS = ("integer", "number", "boolean", "word")
_PATTERNS = {
    "integer": re.compile(r"^[+-]?[0-9]+$"),
    "number": re.compile(r"^[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?$"),
    "boolean": re.compile(r"^(?:true|false|True|False|yes|no|1|0)$"),
    "word": re.compile(r"^[A-Za-z_][A-Za-z0-9_]*$"),
}
_DESCRIBE = {
    "integer": "an integer (digits, optional sign)",
    "number": "a finite number (e.g. 0.82, 8.23e-6, 45)",
    "boolean": "a boolean (true, false, yes, no, 1, 0)",
    "word": "a word (letters, digits, underscores; starting with a letter or underscore)",
}
#: variables the launcher itself passes (never a user's --var)
RESERVED = ("inputs_dir",)
_DECL = re.compile(r"^\s*variable\s+([A-Za-z_][A-Za-z0-9_]*)\s+index\s+(\S+)(.*)$")
_INCLUDE = re.compile(r"^\s*(?:if\s.*then\s+\")?include\s+(\S+?)\"?\s*$")
_KIND_TAG = re.compile(r"\{(" + "|".join(KINDS) + r")\}")
_UNIT = re.compile(r"\[([^\]]*)\]\s*(?:\{\w+\})?\s*$")


@dataclass(frozen=True)
class DeckVariable:
    """One ``index`` variable: ``name``, ``default`` text, ``kind`` (see :data:`KINDS`),
    ``unit`` (the comment's ``[...]``, '' if none), where it is declared (``path``, 1-based ``line``)
    and ``description`` (the comment without its unit and kind tag, blanks collapsed)."""

    name: str
    default: str
    kind: str
    unit: str
    path: str
    line: int
    description: str = ""

    @property
    def where(self) -> str:
        return f"{self.path}:{self.line}"


def infer_kind(default: str) -> str:
    """The kind a default's form implies: boolean (true/false words), integer, number, else word."""
    if default in ("true", "false", "True", "False", "yes", "no"):
        return "boolean"
    for kind in ("integer", "number", "word"):
        if _PATTERNS[kind].match(default):
            return kind
    raise ValueError(f"default {default!r} has no kind (not an integer, number, boolean or word)")


def description(comment: str) -> str:
    """A declaration's comment without its trailing ``[unit]`` and ``{kind}``, blanks collapsed."""
    return " ".join(_UNIT.sub("", _KIND_TAG.sub("", comment)).split())


def check_value(kind: str, value) -> str | None:
    """None when ``value`` (its text) is of ``kind``, else what the kind allows."""
    text = value if isinstance(value, str) else _text(value)
    if _PATTERNS[kind].match(text):
        if kind == "number" and not _finite(text):
            return _DESCRIBE[kind]
        return None
    return _DESCRIBE[kind]


def _finite(text: str) -> bool:
    try:
        return abs(float(text)) < float("inf")
    except ValueError:
        return False


def _text(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    return repr(value) if isinstance(value, float) else str(value)


def declared(deck, inputs_dir) -> dict[str, DeckVariable]:
    """``{name: DeckVariable}`` of every ``index`` variable a deck declares, following its
    ``include``s of repository files in the order the engine reads them (the first declaration
    of a name wins, as in the engines).  Includes of files the deck writes at run time (e.g.
    ``include geometry.in``) are skipped.  Raises ValueError for a declaration without a kind."""
    inputs_dir = Path(inputs_dir).resolve()
    out: dict[str, DeckVariable] = {}
    seen: set[Path] = set()

    def read(path: Path):
        path = path.resolve()
        if path in seen or not path.is_file():
            return
        seen.add(path)
        for k, line in enumerate(path.read_text(errors="replace").splitlines(), start=1):
            m = _DECL.match(line)
            if m:
                name, default, rest = m.group(1), m.group(2), m.group(3)
                if name in out:
                    continue
                comment = rest.split("#", 1)[1] if "#" in rest else ""
                tag = _KIND_TAG.search(comment)
                try:
                    kind = tag.group(1) if tag else infer_kind(default)
                except ValueError as exc:
                    raise ValueError(f"{path}:{k}: variable {name}: {exc}; state it as {{kind}}") from None
                unit = _UNIT.search(comment)
                out[name] = DeckVariable(
                    name, default, kind, unit.group(1).strip() if unit else "", str(path), k, description(comment)
                )
                continue
            m = _INCLUDE.match(line)
            if m:
                target = m.group(1).replace("${inputs_dir}", str(inputs_dir))
                if os.path.isabs(target):
                    read(Path(target))

    read(Path(deck))
    return out


def problem(name: str, value, variables: dict[str, DeckVariable], deck) -> str | None:
    """What is wrong with ``-var name value`` for a deck (None when it is fine): an undeclared
    name (with the closest declared names), a reserved name, or a value not of the variable's kind."""
    if name in RESERVED:
        return f"{name}: set by the launcher itself, not by a --var"
    if name not in variables:
        close = difflib.get_close_matches(name, list(variables), n=3, cutoff=0.6)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        return f"{name}: deck {deck} declares no such variable (no `variable {name} index ...`){hint}"
    var = variables[name]
    allowed = check_value(var.kind, value)
    if allowed:
        return (
            f"{name} = {_text(value) if not isinstance(value, str) else value!r}: not {allowed}; "
            f"deck {deck} declares {name} as {var.kind} ({var.where}, default {var.default}"
            f"{', unit ' + var.unit if var.unit else ''})"
        )
    return None


#: engine commands that set up or change a simulation (echoed by both engines into log.engine);
#: flow control, output text and substitution-only lines are not among them
SIMULATION_COMMANDS = frozenset(
    "atom_modify atom_style boundary change_box comm_modify communicate compute create_atoms create_box "
    "delete_atoms dimension displace_atoms dump dump_modify fix group lattice mass neigh_modify neighbor "
    "newton pair_coeff pair_style processors region reset_timestep run set thermo thermo_modify thermo_style "
    "timestep uncompute undump unfix units velocity".split()
)


def resolved_log(text: str, inputs_dir=None) -> dict:
    """What a deck did, from an engine log (``log.engine``): ``commands``, every echoed simulation
    command (:data:`SIMULATION_COMMANDS`) after substitution, in order, and ``variables``, the
    last substituted definition line of each ``variable`` name.  Lines still holding ``$`` (the
    echo before substitution) are skipped, so two decks that reach the same values by different
    variable names resolve alike.  ``inputs_dir``: the folder the decks ran from, written as
    ``<inputs_dir>`` (runs from two copies of the decks resolve alike)."""
    if inputs_dir is not None:
        text = text.replace(str(Path(inputs_dir).resolve()), "<inputs_dir>")
    commands, variables = [], {}
    for raw in text.splitlines():
        line = _uncomment(raw).strip()
        if not line or "$" in line or _TIMING.search(line):
            continue
        words = line.split()
        if words[0] == "variable" and len(words) >= 3:
            variables[words[1]] = " ".join(words)
        elif words[0] in SIMULATION_COMMANDS:
            commands.append(" ".join(words))
    return {"commands": commands, "variables": variables}


_TIMING = re.compile(r"CPU = |seconds$")


def _uncomment(line: str) -> str:
    """``line`` without its ``#`` comment (a ``#`` inside single, double or triple quotes is text)."""
    quote = None
    for k, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return line[:k]
    return line
