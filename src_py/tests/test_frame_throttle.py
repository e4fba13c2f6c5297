import pytest

from fruitpack.vision.frame_throttle import FrameThrottle


def taken(throttle, stamps):
    return [t for t in stamps if throttle.take(t)]


def test_a_5_hz_camera_throttled_to_1_hz_gives_one_frame_a_second():
    stamps = [0.2 * k for k in range(26)]  # 5 s of a 5 Hz camera
    got = taken(FrameThrottle(1.0), stamps)
    assert got == pytest.approx([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    jittered = [t + (-0.0004 if k % 2 else 0.0004) for k, t in enumerate(stamps)]
    assert len(taken(FrameThrottle(1.0), jittered)) == 6


def test_zero_takes_every_frame_and_a_repeated_stamp_is_dropped_once_throttled():
    stamps = [0.0, 0.1, 0.1, 0.3]
    assert taken(FrameThrottle(0.0), stamps) == stamps
    assert taken(FrameThrottle(2.0), stamps) == [0.0]


def test_an_earlier_stamp_starts_over():
    t = FrameThrottle(1.0)
    assert taken(t, [10.0, 10.5, 2.0, 2.5, 3.0]) == [10.0, 2.0, 3.0]


@pytest.mark.parametrize("bad", [-1.0, float("nan")])
def test_a_negative_or_nan_rate_is_refused(bad):
    with pytest.raises(ValueError, match="max_rate"):
        FrameThrottle(bad)
