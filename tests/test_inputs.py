"""The non-finite number check every input file passes before its schema."""

import math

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
