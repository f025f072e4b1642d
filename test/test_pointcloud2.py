import numpy as np
import pytest
from sensor_msgs.msg import PointCloud2, PointField

from armaware_ros.cloud_checks import CloudError, check_object_cloud
from armaware_ros.ros.pointcloud2 import PointCloudError, create_cloud_xyz, read_points, read_xyz


def _cloud(structured: np.ndarray, fields, height=1, row_pad=0, bigendian=False) -> PointCloud2:
    msg = PointCloud2()
    msg.height = height
    msg.width = structured.shape[0] // height
    msg.fields = fields
    msg.is_bigendian = bigendian
    msg.point_step = structured.dtype.itemsize
    msg.row_step = msg.width * msg.point_step + row_pad
    rows = structured.tobytes()
    if row_pad:
        step = msg.width * msg.point_step
        rows = b"".join(rows[i:i + step] + b"\xab" * row_pad for i in range(0, len(rows), step))
    msg.data = rows
    return msg


def test_xyz_round_trip_float32():
    pts = np.random.default_rng(0).normal(size=(500, 3))
    out = read_xyz(create_cloud_xyz(pts))
    np.testing.assert_allclose(out, pts.astype(np.float32), rtol=0, atol=0)


def test_extra_fields_padding_and_rgb():
    # x y z float32, then a uint32 rgb and a float32 intensity, with 4 bytes of padding per point.
    dtype = np.dtype({"names": ["x", "y", "z", "rgb", "intensity"],
                      "formats": ["<f4", "<f4", "<f4", "<u4", "<f4"],
                      "offsets": [0, 4, 8, 16, 20], "itemsize": 28})
    arr = np.zeros(6, dtype=dtype)
    arr["x"], arr["y"], arr["z"] = np.arange(6), np.arange(6) * 2, np.arange(6) * 3
    arr["rgb"] = 0xFF00FF
    arr["intensity"] = 0.5
    fields = [PointField(name="x", offset=0, datatype=7, count=1),
              PointField(name="y", offset=4, datatype=7, count=1),
              PointField(name="z", offset=8, datatype=7, count=1),
              PointField(name="rgb", offset=16, datatype=6, count=1),
              PointField(name="intensity", offset=20, datatype=7, count=1)]
    msg = _cloud(arr, fields, height=2, row_pad=5)
    pts = read_xyz(msg)
    np.testing.assert_array_equal(pts[:, 1], np.arange(6) * 2.0)
    structured = read_points(msg)
    assert (structured["rgb"] == 0xFF00FF).all()
    np.testing.assert_array_equal(structured["intensity"], 0.5)


def test_nans_are_dropped_and_counted():
    pts = np.ones((40, 3)) * np.arange(40)[:, None]
    pts[3] = np.nan
    pts[7, 2] = np.inf
    msg = create_cloud_xyz(pts)
    assert not msg.is_dense
    out = read_xyz(msg)
    assert out.shape == (38, 3)
    assert read_xyz(msg, skip_nans=False).shape == (40, 3)


@pytest.mark.parametrize("fmt,datatype", [("<f8", 8), ("<i2", 3), ("<u1", 2), ("<i4", 5)])
def test_non_float32_layouts(fmt, datatype):
    dtype = np.dtype([("x", fmt), ("y", fmt), ("z", fmt)])
    arr = np.zeros(10, dtype=dtype)
    arr["x"], arr["y"], arr["z"] = np.arange(10), 1, 2
    size = np.dtype(fmt).itemsize
    fields = [PointField(name=n, offset=i * size, datatype=datatype, count=1) for i, n in enumerate("xyz")]
    out = read_xyz(_cloud(arr, fields))
    np.testing.assert_array_equal(out[:, 0], np.arange(10))
    np.testing.assert_array_equal(out[:, 2], 2)


def test_big_endian_float64():
    arr = np.zeros(4, dtype=[("x", ">f8"), ("y", ">f8"), ("z", ">f8")])
    arr["x"] = [1.5, -2.0, 3.25, 1e-3]
    fields = [PointField(name=n, offset=8 * i, datatype=8, count=1) for i, n in enumerate("xyz")]
    out = read_xyz(_cloud(arr, fields, bigendian=True))
    np.testing.assert_array_equal(out[:, 0], [1.5, -2.0, 3.25, 1e-3])


def test_missing_xyz_and_bad_types_name_the_problem():
    arr = np.zeros(5, dtype=[("x", "<f4"), ("y", "<f4"), ("w", "<f4")])
    fields = [PointField(name=n, offset=4 * i, datatype=7, count=1) for i, n in enumerate("xyw")]
    with pytest.raises(PointCloudError, match="no z field"):
        read_xyz(_cloud(arr, fields))
    fields[2] = PointField(name="z", offset=8, datatype=42, count=1)
    with pytest.raises(PointCloudError, match="unsupported PointField datatype 42"):
        read_xyz(_cloud(arr, fields))


def test_truncated_data_is_an_error():
    msg = create_cloud_xyz(np.zeros((10, 3)))
    msg.data = bytes(msg.data)[:-12]
    with pytest.raises(PointCloudError, match="data holds 108 bytes"):
        read_xyz(msg)


def test_object_cloud_checks():
    rng = np.random.default_rng(1)
    check_object_cloud(rng.normal(size=(100, 3)))
    with pytest.raises(CloudError, match="empty"):
        check_object_cloud(np.zeros((0, 3)))
    with pytest.raises(CloudError, match="at least 32"):
        check_object_cloud(rng.normal(size=(10, 3)))
    with pytest.raises(CloudError, match="identical"):
        check_object_cloud(np.ones((50, 3)))
    with pytest.raises(CloudError, match="above the limit"):
        check_object_cloud(rng.normal(size=(100, 3)), max_points=50)
