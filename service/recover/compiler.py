"""Compile OntoThor (``ontology_ttl/*.ttl``) into Prolog facts (``prolog/generated/ontothor.pl``).

The Turtle files are the only source of the ontology; the Prolog file is derived from them and
never edited by hand.  This module is the one place that knows how one becomes the other
(docs/INTERNALS.md §2):

* every RDF triple becomes one fact ``ot(Subject, Predicate, Object)`` of module ``ontothor``;
* an ``ot:`` IRI becomes its local name as an atom (``'Mug'``); ``rdf:type``,
  ``rdfs:subClassOf``, ``rdfs:comment`` and ``rdfs:label`` become ``type``, ``subClassOf``,
  ``comment`` and ``label``; an IRI in another well-known namespace becomes ``'prefix:local'``
  (``'owl:Class'``); any other IRI becomes the full IRI as an atom;
* a string literal becomes a Prolog string (a language tag, if any, is dropped), an integer an
  integer, a decimal/double a float and a boolean the atom ``true``/``false``;
* the facts are deduplicated and sorted in the standard order of terms, so the output depends
  only on the *meaning* of the Turtle, not on rdflib's iteration order or Python's hash seed;
* a fact ``source_sha256(Hex)`` records the SHA-256 of the concatenated TTL files (sorted by
  name), so :func:`is_stale` can tell without parsing anything whether the file is current.

Why the careful quoting: object ids, labels and comments can contain anything (quotes,
backslashes, ``'), halt, ('``, newlines, unicode).  Every atom and string is written through
:func:`quote_atom` / :func:`quote_string`, which escape everything the Prolog reader treats
specially, so the file always reads back as exactly the facts we meant and never as code.
Nothing read from the Turtle is ever evaluated.

The compiler also validates the ontology, because a typo in hand-edited Turtle would otherwise
surface much later as a rule that silently never fires.  It rejects blank nodes (they have no
stable name, so they could not become stable Prolog atoms), ``owl:Class`` es and properties
without an ``rdfs:comment``, classes without ``rdfs:subClassOf``, ``ot:`` names that are used
but never declared, subclass cycles, concrete (leaf) failure classes that no recovery strategy
treats, safety failures without an ``ot:safetyRule``, and malformed recovery strategies (see
:func:`validate`).  All problems are reported at once in one :class:`OntologyError`.

Decisions where INTERNALS.md is silent:

* ``source_sha256/1`` is exported next to ``ot/3`` so Prolog code can report the version too;
  its argument is a quoted atom of 64 lower-case hex digits.
* The output starts with the ``:- module`` and ``:- encoding(utf8)`` directives and only then
  the "do not edit" banner: SWI-Prolog reads the text before an encoding directive in the
  locale's encoding, and under ``LANG=C`` the banner's em dash would raise a warning.
* A leaf failure class needs a strategy that treats *it*; strategies of an ancestor do not
  count, so every concrete failure gets a recovery written for it.
* Relative IRIs resolve against ``http://recover.dev/ontothor`` (never against the file path),
  so the output does not depend on where the checkout lives.
* Recovery templates may use the variables of INTERNALS.md §4 plus ``?blocker`` (the object
  ``blocking`` the failed one), which RemoveBlockingObject needs and §4 does not list.
* The compiler's own output format has a version (:data:`FORMAT_VERSION`); it is written into
  the file and checked by :func:`is_stale`, so changing the compiler also regenerates the file.

A lab's own classes: extra Turtle files or directories (``RECOVER_ONTOLOGY_PATH``, parsed by
:func:`extra_source_files`) are compiled *together with* the shipped ``ontology_ttl/*.ttl``:
one graph, one validation (so a lab class may use every shipped class and property, and a
typo in it is reported like one in the shipped files), and a digest over all of them (so
editing a lab file makes the output stale).  That output is per configuration and never the
repository's ``prolog/generated/ontothor.pl``: :func:`extra_output_path` names a file in a
cache directory, keyed by the list of extra paths.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import os
import re
import subprocess
import sys
import tempfile
import unicodedata
from collections import defaultdict
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from decimal import Decimal
from pathlib import Path

from rdflib import BNode, Graph, Literal, URIRef
from rdflib.namespace import OWL, RDF, RDFS, XSD
from rdflib.term import Identifier, Node

from . import resources

__all__ = [
    "FORMAT_VERSION",
    "OT",
    "Atom",
    "CompiledOntology",
    "Fact",
    "OntologyError",
    "compile_ontology",
    "compile_text",
    "current_ontology",
    "default_paths",
    "ensure_compiled",
    "extra_output_path",
    "extra_source_files",
    "installed_output_path",
    "is_stale",
    "main",
    "quote_atom",
    "quote_string",
    "source_digest",
    "source_files",
    "swipl_load_check",
    "validate",
]

#: The OntoThor namespace; its IRIs become bare local names in Prolog.
OT = "http://recover.dev/ontothor#"

#: Base for relative IRIs in the Turtle files (independent of the checkout's location).
BASE_IRI = "http://recover.dev/ontothor"

#: Bump when the layout of the generated file changes: :func:`is_stale` then reports stale.
FORMAT_VERSION = 1

#: Predicates with a short fixed Prolog name (INTERNALS.md §2).
SPECIAL_NAMES: dict[str, str] = {
    str(RDF.type): "type",
    str(RDFS.subClassOf): "subClassOf",
    str(RDFS.comment): "comment",
    str(RDFS.label): "label",
}

#: Namespaces written as ``'prefix:local'``.  A fixed table, not the prefixes the Turtle
#: happens to declare, so renaming a prefix in a .ttl file cannot change the output.
KNOWN_NAMESPACES: tuple[tuple[str, str], ...] = (
    ("rdf", str(RDF)),
    ("rdfs", str(RDFS)),
    ("owl", str(OWL)),
    ("xsd", str(XSD)),
    ("skos", "http://www.w3.org/2004/02/skos/core#"),
    ("dcterms", "http://purl.org/dc/terms/"),
    ("dc", "http://purl.org/dc/elements/1.1/"),
)

_INTEGER_TYPES = frozenset(
    str(XSD[name])
    for name in (
        "integer", "int", "long", "short", "byte", "nonNegativeInteger", "positiveInteger",
        "nonPositiveInteger", "negativeInteger", "unsignedLong", "unsignedInt",
        "unsignedShort", "unsignedByte",
    )
)
_FLOAT_TYPES = frozenset(str(XSD[name]) for name in ("decimal", "double", "float"))
_STRING_TYPES = frozenset({str(XSD.string), str(RDF.langString)})

#: Atoms written without quotes: plain lower-case identifiers that are not operators.
_BARE_ATOM = re.compile(r"[a-z][A-Za-z0-9_]*")
_OPERATOR_ATOMS = frozenset(
    "as discontiguous div dynamic initialization is meta_predicate mod module_transparent "
    "multifile public rdiv rem table thread_initialization thread_local volatile xor "
    "tnot divmod".split()
)
_NAMED_ESCAPES = {"\n": "\\n", "\t": "\\t", "\r": "\\r", "\b": "\\b", "\f": "\\f", "\v": "\\v",
                  "\a": "\\a", "\x00": "\\0\\"}

#: Variables a recovery template may use: INTERNALS.md §4 plus ``?blocker`` and ``?origin``.
TEMPLATE_VARIABLES = frozenset(
    "obj replacement container receptacle occupant free_spot sink faucet garbage resume "
    "action target counter blocker origin".split()
)
#: The plan edits of INTERNALS.md §2 (values of ``ot:edit``).
PLAN_EDITS = frozenset(
    "PrefixNow InsertBeforeFailedStep ReplaceObject RemoveObjectSteps RetryAction "
    "ReplaceFailedStep".split()
)
_STEP = re.compile(r"\s*([a-z_][a-z0-9_]*)\s*\(([^()]*)\)\s*")
_VARIABLE = re.compile(r"\?([a-z_][a-z0-9_]*)")

_SHA_FACT = re.compile(r"^source_sha256\('([0-9a-f]{64})'\)\.$", re.MULTILINE)
_FORMAT_LINE = re.compile(r"^% Compiler format: (\d+)$", re.MULTILINE)

PrologValue = str | int | float | bool


class OntologyError(ValueError):
    """The Turtle cannot be compiled; ``problems`` lists every offence found, one per entry."""

    def __init__(self, problems: Sequence[str]) -> None:
        self.problems: list[str] = list(problems)
        lines = "\n".join(f"  - {problem}" for problem in self.problems)
        super().__init__(f"OntoThor is invalid ({len(self.problems)} problem(s)):\n{lines}")


@dataclass(frozen=True)
class Atom:
    """A Prolog atom, kept apart from Prolog strings (both are ``str`` in Python)."""

    name: str


Term = Atom | str | int | float
Fact = tuple[Term, Term, Term]


@dataclass(frozen=True)
class CompiledOntology:
    """The result of compiling: the file text, the facts it holds and the source digest."""

    text: str
    facts: tuple[Fact, ...]
    digest: str
    files: tuple[str, ...]


# --------------------------------------------------------------------------------------------
# Quoting: the only way text reaches the generated Prolog file.


def _escape(text: str, quote: str) -> str:
    """Escape ``text`` for a Prolog quoted item delimited by ``quote`` (``'`` or ``"``).

    Printable characters (including non-ASCII letters) stay as they are, since the file is
    UTF-8; the quote, the backslash and every control, format, separator or unassigned
    character is written as an escape, so nothing invisible or reader-significant survives.
    (Which characters are "unassigned" follows the running Python's Unicode database; only
    code points assigned in a newer Unicode version could be written differently.)
    """
    out: list[str] = []
    for char in text:
        code = ord(char)
        if char == "\\":
            out.append("\\\\")
        elif char == quote:
            out.append("\\" + quote)
        elif char in _NAMED_ESCAPES:
            out.append(_NAMED_ESCAPES[char])
        elif 0xD800 <= code <= 0xDFFF:
            raise ValueError(f"lone surrogate U+{code:04X} cannot be written to Prolog")
        elif char == " " or (code > 0x20 and unicodedata.category(char)[0] not in "CZ"):
            out.append(char)
        else:
            out.append(f"\\x{code:x}\\")
    return "".join(out)


def quote_atom(name: str) -> str:
    """Return ``name`` as a Prolog atom: bare when that is unambiguous, else single-quoted."""
    if _BARE_ATOM.fullmatch(name) and name not in _OPERATOR_ATOMS:
        return name
    return "'" + _escape(name, "'") + "'"


def quote_string(text: str) -> str:
    """Return ``text`` as a double-quoted Prolog string (the file sets ``double_quotes``)."""
    return '"' + _escape(text, '"') + '"'


def _format_float(value: float) -> str:
    """Write a float so that SWI-Prolog reads it back as the same float (``1.0e-5``, not ``1e-05``)."""
    if not math.isfinite(value):
        raise ValueError(f"non-finite number {value!r} cannot be written to Prolog")
    text = repr(value)
    mantissa, sep, exponent = text.partition("e")
    if "." not in mantissa:
        mantissa += ".0"
    if sep:
        sign = "-" if exponent.startswith("-") else ""
        return f"{mantissa}e{sign}{int(exponent.lstrip('+-'))}"
    return mantissa


def format_term(term: Term) -> str:
    """Write one argument of an ``ot/3`` fact."""
    if isinstance(term, Atom):
        return quote_atom(term.name)
    if isinstance(term, str):
        return quote_string(term)
    if isinstance(term, bool):  # never produced (booleans are atoms), but be explicit
        return "true" if term else "false"
    if isinstance(term, int):
        return str(term)
    return _format_float(term)


def _order_key(term: Term) -> tuple[int, PrologValue, int]:
    """Key sorting terms in SWI-Prolog's standard order: numbers < atoms < strings.

    Numbers compare by value (a float before an equal integer); atoms and strings compare by
    code point, which is what Python's ``str`` comparison does.
    """
    if isinstance(term, Atom):
        return (1, term.name, 0)
    if isinstance(term, str):
        return (2, term, 0)
    return (0, term, 0 if isinstance(term, float) else 1)


def _fact_key(fact: Fact) -> tuple[tuple[int, PrologValue, int], ...]:
    return tuple(_order_key(term) for term in fact)


# --------------------------------------------------------------------------------------------
# Reading the Turtle.


def source_files(ttl_dir: Path) -> list[Path]:
    """The ontology's source files: every ``*.ttl`` directly in ``ttl_dir``, sorted by name."""
    return sorted((p for p in Path(ttl_dir).glob("*.ttl") if p.is_file()), key=lambda p: p.name)


def extra_source_files(spec: str | Sequence[str | Path] | None) -> list[Path]:
    """The lab's extra Turtle files: ``spec`` lists files and directories (a string separated
    by ``os.pathsep``, as in ``RECOVER_ONTOLOGY_PATH``, or a sequence).

    A directory contributes its ``*.ttl`` files sorted by name; a file is taken as given (any
    name).  Order is kept and duplicates are dropped.  A path that does not exist, or a
    directory without ``*.ttl`` files, raises :class:`OntologyError`: a lab that configured an
    ontology file and silently got none would see its classes refused with no clue why.
    """
    if spec is None:
        return []
    items = spec.split(os.pathsep) if isinstance(spec, str) else [str(p) for p in spec]
    files: list[Path] = []
    problems: list[str] = []
    for item in (i.strip() for i in items):
        if not item:
            continue
        path = Path(item).expanduser()
        if path.is_dir():
            found = source_files(path)
            if not found:
                problems.append(f"extra ontology directory {path} holds no *.ttl file")
            files.extend(found)
        elif path.is_file():
            files.append(path)
        else:
            problems.append(f"extra ontology file {path} does not exist")
    if problems:
        raise OntologyError(problems)
    resolved = list(dict.fromkeys(p.resolve() for p in files))
    return resolved


def extra_output_path(extra: Sequence[Path], cache_dir: Path | None = None) -> Path:
    """Where the ontology compiled with the ``extra`` files goes: ``<cache>/<key>/ontothor.pl``.

    The key hashes the extra files' resolved paths, so each configuration has its own file
    (two labs on one machine do not overwrite each other) while the content digest inside the
    file still decides staleness.  ``cache_dir`` defaults to :func:`recover.resources.cache_dir`
    (``~/.cache/recover/ontology``, or a temp dir when that cannot be written).  The directory
    holds only ``ontothor.pl``, because the bridge points Prolog's ``recover_ontology`` search
    path at it.
    """
    if cache_dir is None:
        cache_dir = resources.cache_dir()
    key = hashlib.sha256("\n".join(str(Path(p).resolve()) for p in extra).encode("utf-8"))
    return Path(cache_dir) / key.hexdigest()[:16] / "ontothor.pl"


def _all_files(ttl_dir: Path, extra: Sequence[Path]) -> list[Path]:
    """The shipped files, then the extra ones (the order the digest and the parser use)."""
    shipped = source_files(ttl_dir)
    seen = {p.resolve() for p in shipped}
    return shipped + [p for p in extra if Path(p).resolve() not in seen]


def source_digest(files: Iterable[Path]) -> str:
    """SHA-256 (hex) of the files' bytes concatenated in the given order."""
    digest = hashlib.sha256()
    for path in files:
        digest.update(path.read_bytes())
    return digest.hexdigest()


def _load(files: Sequence[Path]) -> tuple[Graph, list[str]]:
    """Parse every file into one graph; return it with the problems found while parsing.

    Each file is parsed on its own first so that syntax errors and blank nodes can be
    reported with the file they are in.
    """
    merged = Graph()
    problems: list[str] = []
    for path in files:
        graph = Graph()
        try:
            graph.parse(path, format="turtle", publicID=BASE_IRI)
        except Exception as exc:  # noqa: BLE001 - rdflib raises several unrelated types for syntax errors
            problems.append(f"{path.name}: cannot parse Turtle: {exc}")
            continue
        blank = sorted(
            {_show(s) + " " + _show(p) + " " + _show(o) for s, p, o in graph
             if isinstance(s, BNode) or isinstance(o, BNode)}
        )
        for triple in blank:
            problems.append(
                f"{path.name}: blank node in triple ({triple}); give the resource an ot: name"
            )
        merged += graph
    return merged, problems


def _show(node: object) -> str:
    """A short readable rendering of an RDF node for error messages."""
    if isinstance(node, URIRef):
        text = str(node)
        if text.startswith(OT):
            return "ot:" + text[len(OT):]
        for prefix, namespace in KNOWN_NAMESPACES:
            if text.startswith(namespace):
                return f"{prefix}:{text[len(namespace):]}"
        return f"<{text}>"
    if isinstance(node, BNode):
        return "[]"
    return repr(str(node))


# --------------------------------------------------------------------------------------------
# RDF -> Prolog terms.


def _iri_term(iri: URIRef) -> Atom:
    text = str(iri)
    if text in SPECIAL_NAMES:
        return Atom(SPECIAL_NAMES[text])
    if text.startswith(OT):
        return Atom(text[len(OT):])
    for prefix, namespace in KNOWN_NAMESPACES:
        if text.startswith(namespace) and len(text) > len(namespace):
            return Atom(f"{prefix}:{text[len(namespace):]}")
    return Atom(text)


def _literal_term(literal: Literal) -> Term:
    datatype = str(literal.datatype) if literal.datatype is not None else None
    if literal.language is not None or datatype is None or datatype in _STRING_TYPES:
        return str(literal)
    if getattr(literal, "ill_typed", False):
        raise ValueError(f"ill-typed literal {str(literal)!r}^^{_show(literal.datatype)}")
    value = literal.toPython()
    if datatype == str(XSD.boolean):
        if not isinstance(value, bool):
            raise ValueError(f"ill-typed boolean {str(literal)!r}")
        return Atom("true" if value else "false")
    if datatype in _INTEGER_TYPES:
        if not isinstance(value, int) or isinstance(value, bool):
            raise ValueError(f"ill-typed integer {str(literal)!r}")
        return int(value)
    if datatype in _FLOAT_TYPES:
        if not isinstance(value, (int, float, Decimal)):
            raise ValueError(f"ill-typed number {str(literal)!r}")
        return float(value)
    raise ValueError(
        f"literal {str(literal)!r} has unsupported datatype {_show(literal.datatype)} "
        "(use a plain string, an integer, a decimal/double or a boolean)"
    )


def _node_term(node: object) -> Term:
    if isinstance(node, URIRef):
        return _iri_term(node)
    if isinstance(node, Literal):
        return _literal_term(node)
    raise ValueError(f"cannot translate {_show(node)} (blank nodes are not allowed)")


def _facts(graph: Graph) -> tuple[list[Fact], list[str]]:
    """Translate every triple; return the sorted, deduplicated facts and translation problems."""
    problems: list[str] = []
    facts: set[Fact] = set()
    for s, p, o in graph:
        try:
            facts.add((_node_term(s), _node_term(p), _node_term(o)))
        except ValueError as exc:
            problems.append(f"triple ({_show(s)} {_show(p)} {_show(o)}): {exc}")
    for fact in facts:  # make sure every atom and string can be written (surrogates, NaN)
        try:
            for term in fact:
                format_term(term)
        except ValueError as exc:
            problems.append(f"fact {fact!r}: {exc}")
    return sorted(facts, key=_fact_key), sorted(set(problems))


# --------------------------------------------------------------------------------------------
# Validation.


def _terms(nodes: Iterable[Node]) -> set[Identifier]:
    """The terms of a graph parsed from Turtle, typed as what they are.

    rdflib types a graph's terms as ``Node``, which has no ordering; every term Turtle can
    produce is an ``Identifier`` (URIRef, BNode or Literal), ordered the way rdflib orders
    them, so the checks below can sort them for a stable report."""
    return {n for n in nodes if isinstance(n, Identifier)}


def _ot_name(node: object) -> str | None:
    if isinstance(node, URIRef) and str(node).startswith(OT):
        return str(node)[len(OT):]
    return None


def _parse_template(template: str) -> list[tuple[str, list[str]]] | str:
    """Parse a recovery template into ``(action, [variables])`` steps, or return an error text.

    The grammar is INTERNALS.md §4: a comma-separated list of ``name(?var, ...)`` steps, or a
    lone ``?action`` (the failed action itself, written as step ``("?action", [])``).
    """
    steps: list[tuple[str, list[str]]] = []
    rest = template.strip()
    if not rest:
        return steps
    while rest:
        if rest.startswith("?action"):
            steps.append(("?action", []))
            rest = rest[len("?action"):]
        else:
            match = _STEP.match(rest)
            if not match:
                return f"cannot read a step at {rest[:40]!r}"
            args = [a.strip() for a in match.group(2).split(",")] if match.group(2).strip() else []
            for arg in args:
                var = _VARIABLE.fullmatch(arg)
                if not var:
                    return f"argument {arg!r} of {match.group(1)} is not a ?variable"
                if var.group(1) not in TEMPLATE_VARIABLES:
                    return f"unknown template variable ?{var.group(1)}"
            steps.append((match.group(1), args))
            rest = rest[match.end():]
        rest = rest.strip()
        if rest.startswith(","):
            rest = rest[1:].strip()
            if not rest:
                return "trailing comma"
        elif rest:
            return f"expected ',' before {rest[:40]!r}"
    return steps


def validate(graph: Graph) -> list[str]:
    """Check the ontology's own conventions; return one readable line per problem.

    Checks (each names its offenders):

    * every ``owl:Class`` has an ``rdfs:comment`` and an ``rdfs:subClassOf``, every ``ot:``
      name in an ``rdfs:subClassOf`` is an ``owl:Class``, and every declared property has an
      ``rdfs:comment``;
    * every ``ot:`` name that is used is declared (is the subject of some ``rdf:type``), which
      catches typos such as ``ot:Tomatoe``; local names may not shadow the fixed Prolog names
      (``type``, ``subClassOf``, ``comment``, ``label``) nor contain ``:``;
    * ``rdfs:subClassOf`` has no cycles (the Prolog class closure relies on that);
    * every leaf class under ``ot:Failure`` is treated by at least one ``ot:RecoveryStrategy``,
      and every class under ``ot:SafetyFailure`` states its ``ot:safetyRule``;
    * every strategy treats a failure class and has exactly one integer ``ot:priority``,
      one ``ot:instruction``, one ``ot:template`` and one ``ot:edit`` of :data:`PLAN_EDITS`;
      its ``ot:appliesWhen`` values are ``ot:RecoveryCondition`` s, and its template parses,
      uses known actions (``ot:actionName``) with their ``ot:arity`` and only the variables
      of :data:`TEMPLATE_VARIABLES`.
    """
    problems: list[str] = []
    ot = lambda local: URIRef(OT + local)  # noqa: E731 - a local shorthand

    classes = _terms(graph.subjects(RDF.type, OWL.Class))
    for cls in sorted(classes):
        if (cls, RDFS.comment, None) not in graph:
            problems.append(f"class {_show(cls)} has no rdfs:comment")
        if (cls, RDFS.subClassOf, None) not in graph:
            problems.append(f"class {_show(cls)} has no rdfs:subClassOf (use owl:Thing for a root)")
    in_hierarchy = _terms(n for pair in graph.subject_objects(RDFS.subClassOf) for n in pair)
    for term in sorted(n for n in in_hierarchy if _ot_name(n) is not None and n not in classes):
        problems.append(f"{_show(term)} appears in rdfs:subClassOf but is not an owl:Class")
    property_types = (OWL.ObjectProperty, OWL.DatatypeProperty, OWL.AnnotationProperty)
    for prop in sorted(_terms(p for t in property_types for p in graph.subjects(RDF.type, t))):
        if (prop, RDFS.comment, None) not in graph:
            problems.append(f"property {_show(prop)} has no rdfs:comment")

    declared = set(graph.subjects(RDF.type, None))
    used: dict[str, str] = {}
    for s, p, o in graph:
        for node in (s, p, o):
            local = _ot_name(node)
            if local is not None and node not in declared:
                used.setdefault(local, f"{_show(s)} {_show(p)} {_show(o)}")
            if local is not None and (local in SPECIAL_NAMES.values() or ":" in local or not local):
                problems.append(f"ot name {local!r} clashes with the compiled form's fixed names")
    for local in sorted(used):
        problems.append(f"ot:{local} is used but never declared (e.g. in: {used[local]})")

    parents: dict[Identifier, set[URIRef]] = defaultdict(set)
    children: dict[Identifier, set[URIRef]] = defaultdict(set)
    for child, parent in graph.subject_objects(RDFS.subClassOf):
        if isinstance(child, URIRef) and isinstance(parent, URIRef):
            parents[child].add(parent)
            children[parent].add(child)

    def ancestors(cls: Identifier) -> set[URIRef]:
        seen: set[URIRef] = set()
        stack = list(parents[cls])
        while stack:
            node = stack.pop()
            if node not in seen:
                seen.add(node)
                stack.extend(parents[node])
        return seen

    for cls in sorted(parents):
        if cls in ancestors(cls):
            problems.append(f"class {_show(cls)} is its own ancestor (rdfs:subClassOf cycle)")

    strategies = sorted(_terms(graph.subjects(RDF.type, ot("RecoveryStrategy"))))
    treated: set[URIRef] = set()
    for strategy in strategies:
        treated.update(o for o in graph.objects(strategy, ot("treats")) if isinstance(o, URIRef))

    failure, safety = ot("Failure"), ot("SafetyFailure")
    for cls in sorted(classes):
        lineage = ancestors(cls)
        if failure in lineage and not children[cls] and cls not in treated:
            problems.append(
                f"failure class {_show(cls)} has no recovery strategy (no ot:RecoveryStrategy "
                "with ot:treats it)"
            )
        if safety in lineage and (cls, ot("safetyRule"), None) not in graph:
            problems.append(f"safety failure {_show(cls)} has no ot:safetyRule")

    arity: dict[str, int | None] = {}
    for action_class, name in graph.subject_objects(ot("actionName")):
        value = graph.value(action_class, ot("arity"))
        arity[str(name)] = int(value.toPython()) if isinstance(value, Literal) else None
    conditions = set(graph.subjects(RDF.type, ot("RecoveryCondition")))
    failure_classes = {c for c in classes if failure in ancestors(c)}

    for strategy in strategies:
        label = _show(strategy)
        targets = list(graph.objects(strategy, ot("treats")))
        if not targets:
            problems.append(f"strategy {label} treats no failure class")
        for target in targets:
            if target not in failure_classes:
                problems.append(f"strategy {label} treats {_show(target)}, not a Failure subclass")
        for prop_name, kind in (("priority", "integer"), ("instruction", "string"),
                                ("template", "string"), ("edit", "plan edit")):
            values = list(graph.objects(strategy, ot(prop_name)))
            if len(values) != 1:
                problems.append(f"strategy {label} needs exactly one ot:{prop_name} ({kind}), "
                                f"has {len(values)}")
        for value in graph.objects(strategy, ot("priority")):
            if not (isinstance(value, Literal) and isinstance(value.toPython(), int)):
                problems.append(f"strategy {label}: ot:priority must be an integer")
        for value in graph.objects(strategy, ot("edit")):
            if _ot_name(value) not in PLAN_EDITS:
                problems.append(f"strategy {label}: ot:edit {_show(value)} is not one of "
                                f"{', '.join(sorted(PLAN_EDITS))}")
        for value in graph.objects(strategy, ot("appliesWhen")):
            if value not in conditions:
                problems.append(f"strategy {label}: ot:appliesWhen {_show(value)} is not an "
                                "ot:RecoveryCondition")
        for value in graph.objects(strategy, ot("template")):
            parsed = _parse_template(str(value))
            if isinstance(parsed, str):
                problems.append(f"strategy {label}: template {str(value)!r}: {parsed}")
                continue
            for action, args in parsed:
                if action == "?action":
                    continue
                if action not in arity:
                    problems.append(f"strategy {label}: template uses unknown action {action!r}")
                elif arity[action] is not None and arity[action] != len(args):
                    problems.append(f"strategy {label}: {action} takes {arity[action]} "
                                    f"argument(s), template gives {len(args)}")
    return problems


# --------------------------------------------------------------------------------------------
# Writing.


def _render(facts: Sequence[Fact], digest: str, files: Sequence[str]) -> str:
    lines = [
        ":- module(ontothor, [ot/3, source_sha256/1]).",
        ":- encoding(utf8).",
        "",
        "% OntoThor, compiled.",
        "%",
        "% Generated by `recover compile` from ontology_ttl/*.ttl — do not edit.",
        "% Edit the Turtle files instead; the service recompiles this file when it is stale.",
        "%",
        f"% Compiler format: {FORMAT_VERSION}",
        f"% Sources: {', '.join(files)}",
        f"% Facts: {len(facts)}",
        "",
        ":- set_prolog_flag(double_quotes, string).",
        "",
        "%! source_sha256(?Hex:atom) is det.",
        "%",
        "%  SHA-256 of the concatenated sorted TTL files this file was compiled from.",
        f"source_sha256('{digest}').",
        "",
        "%! ot(?Subject, ?Predicate, ?Object) is nondet.",
        "%",
        "%  One fact per RDF triple of OntoThor.  ot: IRIs are bare local names; rdf:type,",
        "%  rdfs:subClassOf, rdfs:comment and rdfs:label are type, subClassOf, comment and",
        "%  label; other IRIs are 'prefix:local'; literals are strings, integers, floats or",
        "%  true/false.  Sorted in the standard order of terms.",
    ]
    lines.extend(
        f"ot({format_term(s)}, {format_term(p)}, {format_term(o)})." for s, p, o in facts
    )
    return "\n".join(lines) + "\n"


def compile_text(ttl_dir: Path, extra: Sequence[Path] = ()) -> CompiledOntology:
    """Parse, validate and translate ``ttl_dir/*.ttl`` (and the ``extra`` files, together);
    raise :class:`OntologyError` if invalid."""
    if not source_files(ttl_dir):
        raise OntologyError([f"no *.ttl files in {ttl_dir}"])
    files = _all_files(ttl_dir, extra)
    graph, problems = _load(files)
    facts, translation_problems = _facts(graph)
    problems += translation_problems
    if not any("cannot parse Turtle" in problem for problem in problems):
        # A file that did not parse would make validation report spurious missing names.
        problems += validate(graph)
    if problems:
        raise OntologyError(list(dict.fromkeys(problems)))
    digest = source_digest(files)
    shipped = len(source_files(ttl_dir))
    names = tuple(p.name if i < shipped else str(p) for i, p in enumerate(files))
    return CompiledOntology(_render(facts, digest, names), tuple(facts), digest, names)


def _write_atomically(out: Path, data: bytes) -> None:
    """Replace ``out`` in one step, so a concurrent reader never sees half a file."""
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{out.name}.", suffix=".tmp", dir=out.parent)
    try:
        with os.fdopen(fd, "wb") as handle:
            handle.write(data)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, out)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def compile_ontology(ttl_dir: Path, out: Path, extra: Sequence[Path] = ()) -> bool:
    """Compile ``ttl_dir/*.ttl`` (plus ``extra``) into ``out``; return True when the file was
    (re)written.

    The file is left untouched (False) when it already holds exactly the new text, so its
    mtime only changes when its content does.  Raises :class:`OntologyError` when the
    ontology is invalid; ``out`` is then not modified.
    """
    compiled = compile_text(Path(ttl_dir), extra)
    data = compiled.text.encode("utf-8")
    out = Path(out)
    if out.is_file() and out.read_bytes() == data:
        return False
    _write_atomically(out, data)
    return True


def is_stale(ttl_dir: Path, out: Path, extra: Sequence[Path] = ()) -> bool:
    """True when ``out`` is missing or was not compiled, by this compiler format, from the
    current content of ``ttl_dir/*.ttl`` and the ``extra`` files.

    Cheap by design (it hashes the sources and reads the compiled file's header, but parses
    no Turtle), so the service can call it at every start.
    """
    out = Path(out)
    if not out.is_file():
        return True
    try:
        text = out.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return True
    sha = _SHA_FACT.search(text)
    fmt = _FORMAT_LINE.search(text)
    if sha is None or fmt is None or int(fmt.group(1)) != FORMAT_VERSION:
        return True
    return sha.group(1) != source_digest(_all_files(Path(ttl_dir), extra))


def ensure_compiled(ttl_dir: Path, out: Path, extra: Sequence[Path] = ()) -> bool:
    """Recompile ``out`` if it is stale; return True when it was rewritten."""
    if is_stale(ttl_dir, out, extra):
        return compile_ontology(ttl_dir, out, extra)
    return False


def swipl_load_check(out: Path, *, swipl: str = "swipl", timeout: float = 60.0) -> str:
    """Load ``out`` in a fresh SWI-Prolog and return everything it printed (warnings, errors).

    An empty string means the file loads cleanly.  Used by ``recover compile --check`` and the
    tests; the service itself loads the file through the bridge.
    """
    # The path travels as a command-line argument, never inside the goal text.
    goal = "current_prolog_flag(argv, Argv), last(Argv, File), use_module(File), halt"
    proc = subprocess.run(
        [swipl, "-q", "-g", goal, "-t", "halt(1)",
         "--", str(Path(out).resolve())],
        capture_output=True, text=True, timeout=timeout, check=False,
    )
    output = (proc.stdout + proc.stderr).strip()
    if proc.returncode != 0 and not output:
        output = f"swipl exited with status {proc.returncode}"
    return output


# --------------------------------------------------------------------------------------------
# Command line.


def default_paths() -> tuple[Path, Path]:
    """``(ontology_ttl, prolog/generated/ontothor.pl)`` that ``recover compile`` works on.

    The working directory wins when it holds ``ontology_ttl/`` (running from a checkout);
    otherwise the data :mod:`recover.resources` finds: the checkout this module lives in, or,
    from an installed wheel, the shipped Turtle with an output in the user's cache (nothing is
    ever written inside site-packages; see :func:`current_ontology`).
    """
    cwd = Path.cwd()
    if (cwd / "ontology_ttl").is_dir():
        return cwd / "ontology_ttl", cwd / "prolog" / "generated" / "ontothor.pl"
    ttl_dir = resources.ontology_ttl_dir()
    if resources.from_source_tree():
        return ttl_dir, resources.compiled_ontology()
    return ttl_dir, installed_output_path(ttl_dir)


def installed_output_path(ttl_dir: Path, cache_dir: Path | None = None) -> Path:
    """Where OntoThor is recompiled when the shipped file is stale and must not be rewritten
    (an installed wheel): ``<cache>/shipped-<key>/ontothor.pl``, keyed by the Turtle
    directory's path so two installs (two venvs) do not share one file."""
    if cache_dir is None:
        cache_dir = resources.cache_dir()
    key = hashlib.sha256(str(Path(ttl_dir).resolve()).encode("utf-8")).hexdigest()[:16]
    return Path(cache_dir) / f"shipped-{key}" / "ontothor.pl"


def current_ontology(ttl_dir: Path | None = None, shipped: Path | None = None) -> Path:
    """The compiled OntoThor to load, compiling it first if the shipped file is stale.

    From a checkout the shipped file itself (``prolog/generated/ontothor.pl``) is rewritten,
    as ``recover compile`` would.  From an installed wheel the shipped file is only read: when
    it is current it is returned as is (the normal case: the wheel carries a matching pair),
    and when it is stale the Turtle is compiled into :func:`installed_output_path` instead.
    """
    ttl_dir = resources.ontology_ttl_dir() if ttl_dir is None else Path(ttl_dir)
    shipped = resources.compiled_ontology() if shipped is None else Path(shipped)
    if not is_stale(ttl_dir, shipped):
        return shipped
    if resources.from_source_tree():
        compile_ontology(ttl_dir, shipped)
        return shipped
    out = installed_output_path(ttl_dir)
    ensure_compiled(ttl_dir, out)
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """``recover compile``: compile the ontology; exit status 0 on success, 1 when invalid."""
    ttl_default, out_default = default_paths()
    parser = argparse.ArgumentParser(
        prog="recover compile",
        description="Compile OntoThor (ontology_ttl/*.ttl) into prolog/generated/ontothor.pl.",
    )
    parser.add_argument("--ttl-dir", type=Path, default=ttl_default,
                        help=f"directory of the Turtle files (default: {ttl_default})")
    parser.add_argument("--out", type=Path, default=out_default,
                        help=f"generated Prolog file (default: {out_default})")
    parser.add_argument("--extra", action="append", default=[], metavar="PATHS",
                        help="extra Turtle files or directories (os.pathsep-separated, may be "
                             "repeated), compiled together with the shipped ones, like "
                             "RECOVER_ONTOLOGY_PATH; give --out too, never the repository's file")
    parser.add_argument("--if-stale", action="store_true",
                        help="do nothing when the output is already current")
    parser.add_argument("--check", action="store_true",
                        help="afterwards, load the output in swipl and fail on any warning")
    args = parser.parse_args(argv)
    try:
        extra = extra_source_files(os.pathsep.join(args.extra)) if args.extra else []
        if extra and Path(args.out).resolve() == out_default.resolve():
            print("recover compile: --extra needs --out: a lab's classes are not compiled into "
                  f"the repository's {out_default}", file=sys.stderr)
            return 1
        if args.if_stale:
            wrote = ensure_compiled(args.ttl_dir, args.out, extra)
        else:
            wrote = compile_ontology(args.ttl_dir, args.out, extra)
    except OntologyError as exc:
        print(f"recover compile: {exc}", file=sys.stderr)
        return 1
    facts = _count_facts(args.out)
    state = "wrote" if wrote else "up to date:"
    print(f"recover compile: {state} {args.out} ({facts} facts)")
    if args.check:
        output = swipl_load_check(args.out)
        if output:
            print(f"recover compile: swipl reported problems loading {args.out}:\n{output}",
                  file=sys.stderr)
            return 1
    return 0


def _count_facts(out: Path) -> int:
    text = Path(out).read_text(encoding="utf-8")
    return sum(1 for line in text.splitlines() if line.startswith("ot("))


if __name__ == "__main__":  # pragma: no cover - `python -m recover.compiler`
    raise SystemExit(main())
