"""StampPairer: the two halves of a free flyer's state (joint_states, base/odom) by stamp."""
from space_docking.nodes.pairing import StampPairer


def test_pairs_in_either_order_and_repairs_duplicates():
    """Catches a pairer that needs joint_states first, pairs halves of different stamps,
    or ignores a re-published state (the plant waiting in lockstep re-sends both)."""
    p = StampPairer()
    assert p.add_a(0, "j0") is None
    assert p.add_b(0, "o0") == ("j0", "o0")
    assert p.add_b(10, "o10") is None  # odometry first this time
    assert p.add_a(20, "j20") is None  # a half of a later state: no pair across stamps
    assert p.add_a(10, "j10") == ("j10", "o10")
    assert p.add_a(10, "j10") == ("j10", "o10")  # re-published: the same pair again
    assert p.add_b(0, "o0") is None  # older than what was paired: ignored
    assert p.add_b(20, "o20") == ("j20", "o20")


def test_buffers_are_bounded():
    """Halves that never find their partner are dropped beyond ``depth`` (no growth)."""
    p = StampPairer(depth=4)
    for k in range(10):
        p.add_a(k, k)
    assert p.dropped == 6 and len(p._a) == 4
    assert p.add_b(9, "o") == (9, "o")
    assert not [k for k in p._a if k < 9]


def test_waiting_a_is_a_first_half_newer_than_the_last_pair():
    """What the controller waits on for a free flyer: a joint_states half still without its
    base/odom. A re-published half of a state already paired is not waiting."""
    p = StampPairer()
    assert not p.waiting_a()
    p.add_a(0, "j0")
    assert p.waiting_a()
    p.add_b(0, "o0")
    assert not p.waiting_a()
    p.add_a(0, "j0")  # re-published: pairs again at once
    assert not p.waiting_a()
    p.add_b(10, "o10")  # odometry first: no first half waits
    assert not p.waiting_a()
    p.add_a(20, "j20")
    assert p.waiting_a()
