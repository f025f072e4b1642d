"""sensor_msgs/PointCloud2 <-> numpy, written for this project (sensor_msgs_py is not a wheel).

The cloud's bytes are viewed through a numpy structured dtype built from `msg.fields`,
honouring point_step padding, row_step padding, endianness and every PointField datatype.
Works on any object with PointCloud2's attributes, so it is testable without a DDS graph.
"""

from __future__ import annotations

import numpy as np

# sensor_msgs/PointField datatype constants -> numpy scalar types.
POINTFIELD_DTYPES = {
    1: np.int8,
    2: np.uint8,
    3: np.int16,
    4: np.uint16,
    5: np.int32,
    6: np.uint32,
    7: np.float32,
    8: np.float64,
}
FLOAT32 = 7


class PointCloudError(ValueError):
    """A PointCloud2 message that cannot be read as the cloud it claims to be."""


def _structured_dtype(msg) -> np.dtype:
    names, formats, offsets = [], [], []
    byte_order = ">" if msg.is_bigendian else "<"
    for field in msg.fields:
        if field.datatype not in POINTFIELD_DTYPES:
            raise PointCloudError(
                f"field '{field.name}' has unsupported PointField datatype {field.datatype}"
                f" (supported: {sorted(POINTFIELD_DTYPES)})"
            )
        if field.name in names:
            raise PointCloudError(f"field '{field.name}' appears twice")
        base = np.dtype(POINTFIELD_DTYPES[field.datatype]).newbyteorder(byte_order)
        count = max(int(field.count), 1)
        names.append(field.name)
        formats.append((base, (count,)) if count > 1 else base)
        offsets.append(int(field.offset))
    try:
        return np.dtype(
            {"names": names, "formats": formats, "offsets": offsets, "itemsize": int(msg.point_step)}
        )
    except ValueError as exc:
        raise PointCloudError(f"fields do not fit in point_step={msg.point_step}: {exc}") from exc


def read_points(msg) -> np.ndarray:
    """All points as a structured array of shape (height * width,) with the message's fields."""
    n_points = int(msg.width) * int(msg.height)
    if n_points == 0:
        return np.zeros(0, dtype=_structured_dtype(msg) if msg.fields else np.dtype([]))
    dtype = _structured_dtype(msg)
    data = bytes(msg.data) if not isinstance(msg.data, (bytes, bytearray, memoryview)) else msg.data
    row_bytes = int(msg.width) * int(msg.point_step)
    if int(msg.row_step) < row_bytes:
        raise PointCloudError(f"row_step={msg.row_step} is smaller than width * point_step = {row_bytes}")
    expected = int(msg.row_step) * int(msg.height)
    if len(data) < expected:
        raise PointCloudError(
            f"data holds {len(data)} bytes but height * row_step = {expected}"
            f" ({msg.height} x {msg.row_step})"
        )
    raw = np.frombuffer(data, dtype=np.uint8, count=expected).reshape(int(msg.height), int(msg.row_step))
    rows = np.ascontiguousarray(raw[:, :row_bytes]).reshape(-1)  # drops row padding
    return rows.view(dtype).reshape(n_points)


def read_xyz(msg, skip_nans: bool = True) -> np.ndarray:
    """The x, y, z coordinates as float64 (N, 3); points with a NaN/inf coordinate are dropped
    when `skip_nans` (a non-dense depth image has them for pixels without a return)."""
    names = [f.name for f in msg.fields]
    missing = [axis for axis in ("x", "y", "z") if axis not in names]
    if missing:
        raise PointCloudError(f"cloud has no {'/'.join(missing)} field(s); fields are {names}")
    for field in msg.fields:
        if field.name in ("x", "y", "z") and max(int(field.count), 1) != 1:
            raise PointCloudError(f"field '{field.name}' has count {field.count}; expected 1")
    points = read_points(msg)
    xyz = np.stack([points[a].astype(np.float64) for a in ("x", "y", "z")], axis=-1).reshape(-1, 3)
    if skip_nans:
        xyz = xyz[np.isfinite(xyz).all(axis=1)]
    return xyz


def create_cloud_xyz(points: np.ndarray, frame_id: str = "base", stamp=None, msg_type=None):
    """A dense float32 x, y, z PointCloud2 (height 1) from an (N, 3) array."""
    if msg_type is None:
        from sensor_msgs.msg import PointCloud2 as msg_type  # noqa: N813 (import only with ROS)
    from sensor_msgs.msg import PointField

    points = np.asarray(points)
    if points.ndim != 2 or points.shape[1] != 3:
        raise ValueError(f"points must have shape (N, 3), got {points.shape}")
    msg = msg_type()
    msg.header.frame_id = frame_id
    if stamp is not None:
        msg.header.stamp = stamp
    msg.height = 1
    msg.width = int(points.shape[0])
    msg.fields = [PointField(name=n, offset=4 * i, datatype=FLOAT32, count=1) for i, n in enumerate("xyz")]
    msg.is_bigendian = False
    msg.point_step = 12
    msg.row_step = 12 * msg.width
    msg.is_dense = bool(np.isfinite(points).all())
    msg.data = np.ascontiguousarray(points, dtype="<f4").tobytes()
    return msg
