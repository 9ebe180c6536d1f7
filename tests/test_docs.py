"""The reference pages agree with the code they describe, so that they cannot go stale silently:
docs/model-format.md documents every table and key a model file may hold (data/model_keys.toml)
and every coefficient a parafoil_aero force takes."""
import re
import tomllib
from pathlib import Path

import pytest

import alexcore as ac
from alexcore.mechanics.model import DATA_DIR

DOC = (Path(__file__).resolve().parents[1] / "docs" / "model-format.md").read_text()
KEYS = tomllib.loads((DATA_DIR / "model_keys.toml").read_text())
ELEMENT_TABLES = ("constraint", "force")
NOT_KEYS = ("top", "element_names", *ELEMENT_TABLES)


def documented(key: str, text: str) -> bool:
    """key is named in a code span of text (`key`, `{ x = [...], f = [...] }`), not as part of a longer name."""
    word = re.compile(rf"(?<![\w.]){re.escape(key)}(?![\w.])")
    return any(word.search(span) for span in re.findall(r"`([^`]+)`", text))


def force_section(kind: str) -> str:
    """The page's section on one force type: from its bold heading to the next one or the next chapter."""
    start = DOC.index(f"**`{kind}`**")
    ends = [i for i in (DOC.find("**`", start + 1), DOC.find("\n## ", start)) if i > 0]
    return DOC[start:min(ends, default=len(DOC))]


@pytest.mark.parametrize("table", KEYS["top"])
def test_every_table_is_documented(table):
    assert re.search(rf"`\[\[?{table}[\].]", DOC), f"docs/model-format.md does not document [{table}]"


@pytest.mark.parametrize("table, key", [(t, k) for t, keys in KEYS.items() if t not in NOT_KEYS for k in keys])
def test_every_key_is_documented(table, key):
    assert documented(key, DOC), f"docs/model-format.md does not document {table}.{key}"


@pytest.mark.parametrize("table, kind, key", [(t, kind, k) for t in ELEMENT_TABLES
                                              for kind, keys in KEYS[t].items() for k in keys])
def test_every_element_key_is_documented(table, kind, key):
    assert documented(key, DOC), f"docs/model-format.md does not document {table} key '{key}'"
    if table == "force" and kind != "common":
        assert documented(key, force_section(kind)), f"the {kind} section of docs/model-format.md lacks '{key}'"


@pytest.mark.parametrize("kind", [k for t in ELEMENT_TABLES for k in KEYS[t] if k != "common"])
def test_every_element_type_is_documented(kind):
    assert documented(kind, DOC), f"docs/model-format.md does not document the type '{kind}'"


def test_every_atmosphere_is_documented():
    section = force_section("parafoil_aero")
    missing = [a for a in KEYS["element_names"]["atmosphere"] if not documented(a, section)]
    assert not missing, f"the parafoil_aero section of docs/model-format.md lacks {missing}"


@pytest.mark.parametrize("table", ELEMENT_TABLES)
def test_every_element_type_is_a_kind_of_the_builder(table):
    """The model file's types are the C++ kinds (one spelling), constraints among constraints."""
    kinds = {k.name: k.is_force for k in ac._core.element_kinds()}
    for kind in (k for k in KEYS[table] if k != "common"):
        assert kinds.get(kind) == (table == "force"), f"{table} type '{kind}' is not a {table} kind of the builder"


def test_every_number_field_of_a_force_kind_is_documented():
    """A force entry takes each number field of its kind by name (parafoil_aero: every coefficient)."""
    for kind in (k for k in ac._core.element_kinds() if k.is_force):
        section = force_section(kind.name)
        missing = [f.name for f in kind.fields if f.type == ac._core.FieldType.param and not documented(f.name, section)]
        assert not missing, f"the {kind.name} section of docs/model-format.md lacks {missing}"
