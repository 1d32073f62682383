"""The shared validator (socialpoint.validation): bad values raise ValueError naming them."""

import numpy as np
import pytest

from socialpoint import validation


@pytest.mark.parametrize("value", [10**400, -(10**400)], ids=["1e400", "-1e400"])
def test_an_int_too_large_for_a_float_is_a_value_error_naming_it(value):
    assert validation.number_problem(value) == f"must be a finite number, got {value!r}"
    with pytest.raises(ValueError, match=r"^x must be a finite number, got -?1000"):
        validation.number("x", value)
    with pytest.raises(ValueError, match=r"^p must be a finite number in \[0, 1\], got "):
        validation.probability("p", value)


def test_large_numbers_a_float_holds_still_pass():
    assert validation.number("x", 10**300) == float(10**300)
    assert validation.number("x", np.int64(2**62), lo=0) == float(2**62)
