"""Which logs a batch takes, their content hash and the vehicle their path names."""

from __future__ import annotations

import hashlib
import os

import pytest

from rumbo.batch.files import content_hash, find_logs, vehicle_of_path
from rumbo.errors import InputError


def _touch(path, data=b"mx,my,mz\n1,2,3\n"):
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_bytes(data)
    return path


def test_folders_are_searched_for_logs_and_bags_are_one_log(tmp_path):
    _touch(tmp_path / "uav-1" / "a.csv")
    _touch(tmp_path / "uav-1" / "b.ulg", b"ULog")
    _touch(tmp_path / "uav-1" / "notes.md", b"not a log")
    _touch(tmp_path / "uav-1" / ".hidden.csv")
    _touch(tmp_path / ".results.parquet.parts" / "part.csv")
    _touch(tmp_path / "uav-2" / "bag" / "metadata.yaml", b"rosbag2_bagfile_information: {}")
    _touch(tmp_path / "uav-2" / "bag" / "bag_0.db3", b"sqlite")
    _touch(tmp_path / "uav-2" / "c.log", b"FMT, 128")
    found = find_logs([str(tmp_path)], vehicle_from="folder")
    names = [os.path.relpath(log.path, tmp_path) for log in found]
    assert names == ["uav-1/a.csv", "uav-1/b.ulg", "uav-2/bag", "uav-2/c.log"]
    assert [log.vehicle for log in found] == ["uav-1", "uav-1", "uav-2", "uav-2"]
    bag = found[2]
    assert bag.size == len(b"rosbag2_bagfile_information: {}") + len(b"sqlite")


def test_globs_files_duplicates_and_exclusions(tmp_path):
    a = _touch(tmp_path / "x" / "a.csv")
    _touch(tmp_path / "x" / "deep" / "b.csv")
    odd = _touch(tmp_path / "odd.dat")  # named explicitly: taken whatever its extension
    found = find_logs(
        [str(tmp_path / "**" / "*.csv"), str(a), str(odd)], exclude=[str(tmp_path / "x" / "deep" / "b.csv")]
    )
    assert [os.path.basename(log.path) for log in found] == ["a.csv", "odd.dat"]
    assert found[0].vehicle is None  # the default rule: only what the log itself records
    with pytest.raises(InputError, match="no logs match"):
        find_logs([str(tmp_path / "*.ulg")])
    with pytest.raises(InputError, match="does not exist"):
        find_logs([str(tmp_path / "missing.csv")])
    with pytest.raises(InputError, match="not a valid one"):
        find_logs([str(a)], vehicle_from="(unclosed")


def test_content_hash_follows_the_bytes_not_the_name(tmp_path):
    a = _touch(tmp_path / "a.csv", b"1,2,3\n")
    b = _touch(tmp_path / "copy" / "renamed.csv", b"1,2,3\n")
    c = _touch(tmp_path / "c.csv", b"1,2,4\n")
    assert content_hash(a) == content_hash(b) == hashlib.blake2b(b"1,2,3\n", digest_size=16).hexdigest()
    assert content_hash(a) != content_hash(c)
    bag = tmp_path / "bag"
    _touch(bag / "metadata.yaml", b"m")
    _touch(bag / "bag_0.mcap", b"data")
    first = content_hash(bag)
    (bag / "bag_0.mcap").write_bytes(b"datA")
    assert content_hash(bag) != first
    (bag / "bag_0.mcap").write_bytes(b"data")
    assert content_hash(bag) == first


@pytest.mark.parametrize(
    ("path", "rule", "vehicle"),
    [
        ("fleet/uav-07/f.ulg", "folder", "uav-07"),
        ("f.ulg", "folder", None),
        ("fleet/2024-05-01_uav-07_3.ulg", r"_(uav-\d+)_", "uav-07"),
        ("fleet/sn1234/f.bin", r"sn(?P<vehicle>\d+)", "1234"),
        ("fleet/sn1234/f.bin", r"sn\d+", "sn1234"),
        ("fleet/f.bin", r"sn\d+", None),
        ("fleet/uav-07/f.ulg", "log", None),
    ],
)
def test_vehicle_of_path(path, rule, vehicle):
    assert vehicle_of_path(path, rule) == vehicle
