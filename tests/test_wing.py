import math

import numpy as np
import pytest

from mjflap.errors import InputError
from mjflap.geometry.wing import DEFAULT_STRIPS, frequency_for_reynolds, load_planform, reduced_frequency, reynolds


def test_planform_is_a_rounded_wing_of_the_required_size():
    p = load_planform()
    s = p.strips()
    assert 0.2 <= s.length <= 0.3
    assert s.mean_chord / s.length == pytest.approx(0.2419, rel=0.005)
    # Not a rectangle: the chord varies strongly root to tip and closes at the tip.
    assert p.c.max() / p.c[0] > 1.2 and p.c[-1] == 0.0


@pytest.mark.parametrize("theta_deg, K", [(90, 0.0385), (40, 0.0865), (30, 0.1154)])
def test_reduced_frequency_matches_the_paper(theta_deg, K):
    s = load_planform().strips()
    assert reduced_frequency(math.radians(theta_deg), s) == pytest.approx(K, rel=0.005)


@pytest.mark.parametrize("re, theta_deg", [(18326, 70), (18326, 90), (10263, 30)])
def test_frequency_for_reynolds_round_trips(re, theta_deg):
    s = load_planform().strips()
    th = math.radians(theta_deg)
    f = frequency_for_reynolds(re, th, s)
    assert reynolds(f, th, s) == pytest.approx(re, rel=1e-12)
    # Eq. 20 by hand: Re = 4 f Theta R cbar / nu.
    assert re == pytest.approx(4 * f * th * s.length * (np.sum(s.c * s.dr) / s.length) / 1.5e-5, rel=1e-12)


def test_default_strip_count_is_converged():
    p = load_planform()
    a, b = p.strips(DEFAULT_STRIPS), p.strips(400)
    assert a.S2 == pytest.approx(b.S2, rel=5e-4)
    assert a.mean_chord == pytest.approx(b.mean_chord, rel=5e-4)


def test_a_strip_count_must_be_an_integer_not_a_bool():
    """``strips=True`` was taken for one strip."""
    p = load_planform()
    for bad in (True, 1.0, "40"):
        with pytest.raises(InputError, match=r"strips = .* is outside the allowed range \[1, 10000\]"):
            p.strips(bad)
    assert p.strips(np.int64(3)).n == 3


def test_bad_planform_files(tmp_path):
    with pytest.raises(InputError, match="does not exist"):
        load_planform(str(tmp_path / "none.csv"))
    bad = tmp_path / "bad.csv"
    bad.write_text("r,c\n0,0.1\n0.1,x\n")
    with pytest.raises(InputError, match="row 2, column 2 is not a number"):
        load_planform(str(bad))
    bad.write_text("r,c\n0.1,0.1\n0.05,0.1\n")
    with pytest.raises(InputError, match="increase"):
        load_planform(str(bad))
    with pytest.raises(InputError, match="strips"):
        load_planform().strips(0)
