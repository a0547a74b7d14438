"""Property tests of the numpy boundary (hypothesis, derandomized so that every run checks the
same cases; HYPOTHESIS_EXAMPLES sets how many): predictions of any finite arrays lie in [0, 1],
NaN and infinities are refused with a one-line adl.AdlError naming the pair and the feature,
as are arrays of strings, objects or complex numbers and arrays of the wrong shape; empty
arrays give empty results of the right shape; non-contiguous arrays (strided, transposed,
Fortran-ordered) give what their contiguous copies give; problems from arrays plan like
problems from the same lists."""

import os

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st
from hypothesis.extra import numpy as hnp

import adl
from conftest import ROOT

settings.register_profile(
    "adl",
    derandomize=True,
    database=None,
    deadline=None,
    max_examples=int(os.environ.get("HYPOTHESIS_EXAMPLES", "100")),
)
settings.load_profile("adl")

PREDICTOR = adl.Predictor.load(ROOT / "models" / "precond")
K = len(PREDICTOR.feature_names)

finite = st.floats(allow_nan=False, allow_infinity=False)
rows = st.integers(0, 12)


def features(n: int) -> st.SearchStrategy[np.ndarray]:
    return hnp.arrays(np.float64, (n, K), elements=finite)


def one_line_error(excinfo: pytest.ExceptionInfo[BaseException]) -> str:
    message = str(excinfo.value)
    assert message and "\n" not in message, repr(message)
    return message


@given(rows.flatmap(lambda n: st.tuples(features(n), features(n))))
def test_any_finite_features_predict_probabilities(pair):
    a, b = pair
    p = PREDICTOR.predict(a, b)
    assert p.shape == (a.shape[0],) and p.dtype == np.float64
    assert np.all((p >= 0.0) & (p <= 1.0)), p


@given(
    rows.map(lambda n: n + 1).flatmap(lambda n: st.tuples(features(n), features(n))),
    st.sampled_from([np.nan, np.inf, -np.inf]),
    st.integers(0, 10_000),
    st.booleans(),
)
def test_nan_or_infinite_features_are_a_one_line_error_naming_the_pair(pair, bad, at, in_test):
    a, b = (x.copy() for x in pair)
    target = b if in_test else a
    i, j = (at // K) % target.shape[0], at % K
    target[i, j] = bad
    with pytest.raises(adl.AdlError) as e:
        PREDICTOR.predict(a, b)
    message = one_line_error(e)
    # The first bad value of the batch is named (this one unless the other array has none).
    assert "features must be finite numbers" in message, message
    assert f"feature {j} ({PREDICTOR.feature_names[j]})" in message, message


@pytest.mark.parametrize(
    "bad",
    [
        np.array([["a"] * K]),
        np.array([[None] * K], dtype=object),
        np.ones((1, K), dtype=complex),
        [[0.1] * (K - 1) + ["x"]],
    ],
    ids=["strings", "objects", "complex", "a list with a string"],
)
def test_arrays_of_non_numbers_are_a_one_line_error(bad):
    good = np.zeros((1, K))
    for call in (PREDICTOR.predict, PREDICTOR.transfer_matrix):
        with pytest.raises(adl.AdlError) as e:
            call(bad, good)
        assert "train_features" in one_line_error(e)
        with pytest.raises(adl.AdlError) as e:
            call(good, bad)
        assert "test_features" in one_line_error(e)


@given(
    st.sampled_from([(K + 1,), (2, K - 1), (2, K + 3), (1, 2, K), ()]),
)
def test_arrays_of_the_wrong_shape_are_a_one_line_error(shape):
    bad = np.zeros(shape)
    with pytest.raises(adl.AdlError) as e:
        PREDICTOR.predict(bad, np.zeros((1, K)))
    one_line_error(e)
    with pytest.raises(adl.AdlError) as e:
        PREDICTOR.transfer_matrix(np.zeros((1, K)), bad)
    one_line_error(e)


def test_empty_arrays_give_empty_results_of_the_right_shape():
    none, three = np.zeros((0, K)), np.zeros((3, K))
    assert PREDICTOR.predict(none, none).shape == (0,)
    assert PREDICTOR.transfer_matrix(none, three).shape == (0, 3)
    assert PREDICTOR.transfer_matrix(three, none).shape == (3, 0)
    assert PREDICTOR.transfer_matrix(none, none).shape == (0, 0)
    # An empty 1-D array or list is no tasks, as an empty 2-D one.
    assert PREDICTOR.transfer_matrix(three, np.zeros(0)).shape == (3, 0)
    assert PREDICTOR.transfer_matrix([], three).shape == (0, 3)
    assert adl.Problem(rho_pre=[], transfer=[]).n == 0
    empty = adl.Problem(rho_pre=np.zeros(0), transfer=np.zeros((0, 0)))
    assert empty.n == 0 and adl.plan(empty).expected_cost == 0.0


@given(rows.map(lambda n: n + 2).flatmap(lambda n: st.tuples(features(2 * n), features(2 * n))))
def test_non_contiguous_arrays_predict_what_their_copies_predict(pair):
    # At least 4 rows: every other row of them is at least 2 rows, which numpy never calls
    # contiguous (a single row it does).
    a, b = pair
    strided_a, strided_b = a[::2], b[1::2]
    assert not strided_a.flags["C_CONTIGUOUS"]
    want = PREDICTOR.predict(np.ascontiguousarray(strided_a), np.ascontiguousarray(strided_b))
    np.testing.assert_array_equal(PREDICTOR.predict(strided_a, strided_b), want)
    fortran = np.asfortranarray(strided_a)
    np.testing.assert_array_equal(PREDICTOR.predict(fortran, strided_b), want)
    transposed = np.ascontiguousarray(strided_a.T).T
    assert not transposed.flags["C_CONTIGUOUS"]
    np.testing.assert_array_equal(PREDICTOR.predict(transposed, strided_b), want)
    np.testing.assert_array_equal(
        PREDICTOR.transfer_matrix(strided_a, strided_b),
        PREDICTOR.transfer_matrix(strided_a.copy(), strided_b.copy()),
    )


probability = st.one_of(st.just(0.0), st.just(1.0), st.floats(0.0, 1.0))


@given(
    st.integers(0, 6).flatmap(
        lambda n: st.tuples(
            hnp.arrays(np.float64, (n,), elements=probability),
            hnp.arrays(np.float64, (n, n), elements=probability),
        )
    )
)
def test_problems_from_arrays_plan_like_problems_from_lists(tables):
    # The empty problem among them: hypothesis found `transfer=[]` (the list of a 0 x 0 table)
    # read as one empty row, refused against 0 values of rho_pre; an empty list is no rows.
    rho, transfer = tables
    from_arrays = adl.Problem(rho_pre=rho, transfer=transfer.T.copy().T)
    from_lists = adl.Problem(rho_pre=rho.tolist(), transfer=transfer.tolist())
    assert from_arrays.to_dict() == from_lists.to_dict()
    a, b = adl.plan(from_arrays, "all"), adl.plan(from_lists, "all")
    assert [p.expected_cost for p in a] == [p.expected_cost for p in b]
    assert all(p.expected_cost >= 0.0 for p in a)


@given(
    st.integers(1, 5).flatmap(lambda n: st.tuples(st.just(n), st.integers(0, n * n))),
    st.sampled_from([np.nan, np.inf, -np.inf, 1.5, -0.1]),
)
def test_problems_with_values_outside_0_1_are_a_one_line_error(size, bad):
    n, at = size
    rho, transfer = np.zeros(n), np.zeros((n, n))
    if at == n * n:
        rho[0] = bad
        field = "rho_pre"
    else:
        transfer[at // n, at % n] = bad
        field = f"transfer[{at // n}][{at % n}]"
    with pytest.raises(adl.AdlError) as e:
        adl.Problem(rho_pre=rho, transfer=transfer)
    assert field in one_line_error(e)
