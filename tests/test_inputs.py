"""The non-finite number check every input file passes before its schema."""

import math

import pytest
from hypothesis import given
from hypothesis import strategies as st

from manipla.inputs import first_non_finite

leaves = st.one_of(
    st.integers(), st.floats(allow_nan=False, allow_infinity=False), st.text(max_size=3), st.booleans(), st.none()
)
documents = st.recursive(
    leaves,
    lambda inner: st.one_of(st.lists(inner, max_size=4), st.dictionaries(st.text(max_size=3), inner, max_size=4)),
    max_leaves=20,
)


@given(documents)
def test_a_document_of_finite_numbers_passes(document):
    assert first_non_finite(document) is None


@given(
    st.lists(
        st.dictionaries(st.sampled_from("abc"), st.floats(allow_nan=False, allow_infinity=False), min_size=1),
        min_size=1,
        max_size=5,
    ),
    st.data(),
    st.sampled_from([math.nan, math.inf, -math.inf]),
)
def test_a_nan_or_infinity_anywhere_is_found_at_its_path(rows, data, bad):
    i = data.draw(st.integers(0, len(rows) - 1))
    key = data.draw(st.sampled_from(sorted(rows[i])))
    rows[i][key] = bad
    path, value = first_non_finite({"rows": rows})
    assert path.startswith(f"rows/{i}/") and (value == bad or math.isnan(value) and math.isnan(bad))
    assert path == f"rows/{i}/{next(k for k, v in rows[i].items() if not math.isfinite(v))}"


def test_a_field_is_named_dotted_with_list_items_in_brackets():
    from manipla.inputs.formats import field_name

    assert field_name(["arms", 0, "base", "xyz_m", 2]) == "arms[0].base.xyz_m[2]"
    assert field_name([]) == "(top level)"


def test_old_names_are_renamed_in_place_in_a_copy_with_one_warning(caplog):
    from manipla.core import InputError
    from manipla.inputs.formats import EACH, Alias, rename_aliases

    aliases = [Alias(("arms", EACH), "yaw", "yaw_deg"), Alias((), "cycle", "cycle_s")]
    data = {"cycle": 1, "arms": [{"name": "a", "yaw": 90, "q": 0}, {"name": "b"}, {"name": "c", "yaw": 0}]}
    with caplog.at_level("WARNING", logger="manipla.inputs"):
        new = rename_aliases(data, aliases, InputError, "f.yaml")
    assert list(new["arms"][0]) == ["name", "yaw_deg", "q"] and new["cycle_s"] == 1 and "yaw" in data["arms"][0]
    (record,) = caplog.records
    assert record.getMessage().endswith("arms[0].yaw -> yaw_deg (and 1 more), cycle -> cycle_s")
    assert rename_aliases(new, aliases, InputError) == new
    with pytest.raises(InputError, match=r"^arms\[1\]\.yaw: give 'yaw_deg' or its deprecated name 'yaw', not both$"):
        rename_aliases({"arms": [{}, {"yaw": 1, "yaw_deg": 1}]}, aliases, InputError)
