"""docs/sprocket_ground.md's conclusions, as runs: m113a1-B MODEL III over the 8" half-round.
The idler strikes the obstacle at 7.8 km/h (as the thesis measured and predicted); the drive
sprocket strikes the ground just after the crossing at 12.8 and 18.9 km/h and not at 7.8, as
the field saw (secs 3.6, 4.3), through the track's ground face outside the sprocket's pitch
circle (estimate TRACK_FACE_DEPTH); without that depth it passes above the ground at every
speed, as it did until this mechanism was kept."""
import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "scripts"))
from sprocket_ground import VEHICLE, crossing  # noqa: E402


@pytest.mark.parametrize("speed, idler, sprocket", [(7.8, True, False), (12.8, False, True),
                                                     (18.9, False, True)])
def test_the_hull_wheels_meet_the_terrain_where_the_field_saw_them(speed, idler, sprocket):
    result, gaps = crossing(VEHICLE, speed)
    assert (result["idler_force"].max() > 0) == idler
    assert (result["sprocket_force"].max() > 500) == sprocket
    # the force is the gap's: a contact circle that never overlaps the terrain carries nothing
    assert (gaps["idler"].min() < 0) == idler and (gaps["sprocket"].min() < 0) == sprocket
    assert min(gaps["hull front"].min(), gaps["hull rear"].min()) > 0.3   # hull bottom clear


def test_without_the_tracks_face_depth_the_sprocket_never_strikes():
    for speed in (12.8, 18.9):
        result, gaps = crossing(VEHICLE, speed, {"sprocket_face_depth": 0.0,
                                                 "idler_face_depth": 0.0})
        assert result["sprocket_force"].max() == 0 and gaps["sprocket"].min() > 0.01
