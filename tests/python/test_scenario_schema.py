"""The scenario JSON Schema against the harness's validator, with tools nobody here wrote.

Every shipped scenario and every file of the bad corpora (`harness/tests/bad_scenarios`,
`harness/tests/scenario_corpus/files`) is judged twice: by `harness validate FILE` (exit 0 or
2), and by `jsonschema` (Draft 7) on the file as a YAML 1.2 editor reads it. ruamel.yaml
parses the YAML into events; the scalars are resolved here by the YAML 1.2 core schema
(`yes` is a string, `1_000` is a string, `<<` is an ordinary key), duplicate keys, unknown
tags, a second document and numbers JSON cannot hold (NaN, infinities) make a file invalid,
and files are read as UTF-8, as the harness reads them.

The two must agree except where the harness enforces a rule JSON Schema cannot state; each
such file is listed in DISAGREEMENTS with that rule. A new disagreement fails the test, and so
does a listed one that went away.
"""

import json
import math
import re
import subprocess
from pathlib import Path

import jsonschema
import pytest
from ruamel.yaml import YAML
from ruamel.yaml import events as ev

ROOT = Path(__file__).resolve().parents[2]
SCHEMA = json.loads((ROOT / "scenarios" / "scenario.schema.json").read_text())
SEQUENCE_SCHEMA = json.loads((ROOT / "scenarios" / "sequence.schema.json").read_text())


def shipped_scenarios():
    """The shipped scenario files: `sequences/` folders hold what they `use`, not scenarios."""
    return [p for p in (ROOT / "scenarios").rglob("*.yaml") if "sequences" not in p.parts]


FILES = sorted(
    shipped_scenarios()
    + list((ROOT / "harness" / "tests" / "bad_scenarios").glob("*.yaml"))
    + list((ROOT / "harness" / "tests" / "scenario_corpus" / "files").glob("*.yaml"))
)

# File -> the rule the harness enforces there that JSON Schema cannot state.
DISAGREEMENTS = {
    "lo-not-below-hi.yaml": "a range's lower end below its upper: a relation between two numbers",
    "joint-range-empty.yaml": "a range's lower end below its upper: a relation between two numbers",
    "stroke-min-above-max.yaml": "stroke min_mm below max_mm: a relation between two keys",
    "grip-hold-over-squeeze.yaml": "grip min_hold_n below max_squeeze_n: a relation between two "
    "keys",
    "step-min-above-run-max.yaml": "a step's override merged with the whole-run checks",
    "grasp-until-reels-below-zero.yaml": "a grasp `until` reels to the step's merged stroke bound",
    "expected-check-disabled-everywhere.yaml": "the expected check enabled somewhere: whole-run "
    "checks merged with every step's",
    "expected-check-disabled-in-every-step.yaml": "the expected check enabled somewhere: whole-run "
    "checks merged with every step's",
    "timeout-shorter-than-waits.yaml": "the waits and holds summed against timeout_s",
    "hold-near-covers-everything.yaml": "value ± tolerance covering the whole range: arithmetic "
    "between two keys",
    "too-many-aliases.yaml": "the parser's alias budget (a limit of the file, not of its values)",
    "seed-exponent.yaml": "`1e3` is a float to YAML but 1000 to JSON Schema, whose integers are "
    "values, not spellings",
    "clear-never-injected.yaml": "a `clear_fault` needs an earlier `inject` of its fault: a rule "
    "between steps",
    "clear-before-inject-in-repeat.yaml": "a `clear_fault` needs an earlier `inject` of its fault "
    "(in playing order, `repeat`s unrolled): a rule between steps",
    "clear-other-fault-injected.yaml": "a `clear_fault` needs an earlier `inject` of its fault: a "
    "rule between steps",
}

FLOAT = re.compile(r"^[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?$")
STANDARD_TAGS = {
    "tag:yaml.org,2002:str", "tag:yaml.org,2002:int", "tag:yaml.org,2002:float",
    "tag:yaml.org,2002:bool", "tag:yaml.org,2002:null", "tag:yaml.org,2002:map",
    "tag:yaml.org,2002:seq", "!!str", "!!int", "!!float", "!!bool", "!!null", "!!map", "!!seq",
}
# Nodes a file may expand to here, aliases included (a bound for this test's memory only).
MAX_NODES = 1_000_000


class NotJson(Exception):
    """The file is not a single JSON-like YAML 1.2 document."""


def core_scalar(value):
    """A plain scalar by the YAML 1.2 core schema."""
    if value in ("", "~", "null", "Null", "NULL"):
        return None
    if value in ("true", "True", "TRUE"):
        return True
    if value in ("false", "False", "FALSE"):
        return False
    if re.fullmatch(r"[-+]?[0-9]+", value):
        return int(value, 10)
    if re.fullmatch(r"0o[0-7]+", value):
        return int(value[2:], 8)
    if re.fullmatch(r"0x[0-9a-fA-F]+", value):
        return int(value[2:], 16)
    if FLOAT.match(value):
        return float(value)
    if re.fullmatch(r"[-+]?\.(inf|Inf|INF)", value):
        return -math.inf if value.startswith("-") else math.inf
    if re.fullmatch(r"\.(nan|NaN|NAN)", value):
        return math.nan
    return value


def tag_of(e):
    """The explicit tag of an event as text (ruamel gives a `Tag` or a string), or None."""
    tag = getattr(e, "tag", None)
    if tag is None:
        return None
    return getattr(tag, "value", None) or str(tag)


def scalar(e):
    tag = tag_of(e)
    if tag is not None and tag != "!" and tag not in STANDARD_TAGS:
        raise NotJson(f"tag {tag}")
    if e.style not in (None, "") and tag is None or tag in ("!", "!!str", "tag:yaml.org,2002:str"):
        return e.value
    value = core_scalar(e.value)
    if tag is None:
        return value
    kind = tag.rsplit(":", 1)[-1].lstrip("!")
    want = {"int": int, "float": (int, float), "bool": bool, "null": type(None)}.get(kind)
    if want is None or not isinstance(value, want) or (kind == "int" and isinstance(value, bool)):
        raise NotJson(f"{e.value!r} is not {tag}")
    return value


class Builder:
    """JSON values from ruamel's parser events, aliases expanded, duplicates refused."""

    def __init__(self, events):
        self.events = iter(events)
        self.anchors = {}
        self.nodes = 0

    def count(self, n=1):
        self.nodes += n
        if self.nodes > MAX_NODES:
            raise NotJson("too many nodes")

    def node(self, e):
        self.count()
        if isinstance(e, ev.AliasEvent):
            if e.anchor not in self.anchors:
                raise NotJson("unknown anchor")
            value, size = self.anchors[e.anchor]
            self.count(size)
            return value
        start = self.nodes
        if isinstance(e, ev.ScalarEvent):
            value = scalar(e)
        elif tag_of(e) not in (None, "!") and tag_of(e) not in STANDARD_TAGS:
            raise NotJson(f"tag {tag_of(e)}")
        elif isinstance(e, ev.SequenceStartEvent):
            value = []
            for item in iter(lambda: next(self.events), None):
                if isinstance(item, ev.SequenceEndEvent):
                    break
                value.append(self.node(item))
        elif isinstance(e, ev.MappingStartEvent):
            value = self.mapping()
        else:
            raise NotJson(f"unexpected {e}")
        if getattr(e, "anchor", None):
            self.anchors[e.anchor] = (value, self.nodes - start)
        return value

    def mapping(self):
        value = {}
        for k in iter(lambda: next(self.events), None):
            if isinstance(k, ev.MappingEndEvent):
                return value
            key = self.node(k)
            if not isinstance(key, str):
                raise NotJson("a key that is not text")
            if key in value:
                raise NotJson(f"duplicate key {key}")
            value[key] = self.node(next(self.events))
        return value

    def document(self):
        for e in self.events:
            if isinstance(e, (ev.StreamStartEvent, ev.DocumentStartEvent)):
                continue
            if isinstance(e, ev.StreamEndEvent):
                return None
            doc = self.node(e)
            rest = [x for x in self.events if not isinstance(x, (ev.DocumentEndEvent, ev.StreamEndEvent))]
            if rest:
                raise NotJson("more than one document")
            return doc
        return None


def schema_verdict(path, schema=None):
    """True when the file is a YAML 1.2 document the schema accepts."""
    try:
        text = path.read_bytes().decode("utf-8-sig")
        doc = Builder(YAML(typ="safe", pure=True).parse(text)).document()
        # JSON has no NaN or infinities: a document holding one is not JSON.
        doc = json.loads(json.dumps(doc, allow_nan=False))
    except Exception:  # NotJson, UnicodeDecodeError, ruamel's parser errors, RecursionError
        return False
    return jsonschema.Draft7Validator(schema or SCHEMA).is_valid(doc)


@pytest.fixture(scope="module")
def harness(harness_exe):
    return harness_exe


def harness_verdict(exe, path):
    proc = subprocess.run([exe, "validate", str(path)], capture_output=True, timeout=60)
    assert proc.returncode in (0, 2), (path, proc.returncode, proc.stderr[-2000:])
    return proc.returncode == 0


def test_the_schema_is_valid_draft_07():
    jsonschema.Draft7Validator.check_schema(SCHEMA)


def test_the_schema_and_the_validator_agree_but_for_rules_json_schema_cannot_state(harness):
    assert len(FILES) >= 150 + 12
    differ = {}
    for path in FILES:
        h, s = harness_verdict(harness, path), schema_verdict(path)
        if h != s:
            differ[path.name] = f"harness {'accepts' if h else 'refuses'}, schema {'accepts' if s else 'refuses'}"
    unexpected = {f: d for f, d in differ.items() if f not in DISAGREEMENTS}
    gone = sorted(set(DISAGREEMENTS) - set(differ))
    assert not unexpected, f"new disagreements: {unexpected}"
    assert not gone, f"listed disagreements that are gone: {gone}"
    # Each listed rule is one the harness enforces: the harness refuses, the schema accepts.
    assert all(d == "harness refuses, schema accepts" for d in differ.values()), differ


def test_every_shipped_scenario_is_valid_for_both(harness):
    for path in sorted(shipped_scenarios()):
        assert harness_verdict(harness, path), path
        assert schema_verdict(path), path


def test_every_shipped_sequence_is_valid_for_the_sequence_schema():
    sequences = sorted((ROOT / "scenarios" / "sequences").glob("*.yaml"))
    assert sequences
    for path in sequences:
        assert schema_verdict(path, SEQUENCE_SCHEMA), path
        # A sequence is not a scenario: the scenario schema refuses it (no name).
        assert not schema_verdict(path), path
