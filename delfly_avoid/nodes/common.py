# Copyright 2026 delfly_avoid developers
# SPDX-License-Identifier: Apache-2.0
"""Shared node plumbing: parameters, diagnostics, QoS, stamps, rate gate, main()."""

import math
import time

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import (FloatingPointRange, IntegerRange, ParameterDescriptor,
                                SetParametersResult)
import rclpy
from rclpy.clock import Clock, ClockType
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy

from .. import params as P
from .. import topics as T
from ..timing import RateGate  # noqa: F401  (re-exported for the nodes)

STEADY = ClockType.STEADY_TIME


def sensor_qos(depth=1):
    """Best-effort keep-last QoS for camera frames: depth 1 keeps only the newest."""
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.BEST_EFFORT)


def descriptor(spec):
    """Build a ParameterDescriptor (description, ranges) from a Param spec."""
    text = spec.description + (f' [{spec.unit}]' if spec.unit else '')
    if spec.choices:
        text += f' One of: {", ".join(map(str, spec.choices))}.'
    d = ParameterDescriptor(description=text, read_only=spec.read_only)
    if spec.kind is float and spec.lo is not None and spec.hi is not None:
        d.floating_point_range = [FloatingPointRange(
            from_value=float(spec.lo), to_value=float(spec.hi), step=0.0)]
    elif spec.kind is int and spec.lo is not None and spec.hi is not None:
        d.integer_range = [IntegerRange(from_value=int(spec.lo), to_value=int(spec.hi),
                                        step=1)]
    else:
        lim = [f'{k} {v}' for k, v in (('min', spec.lo), ('max', spec.hi)) if v is not None]
        if lim:
            d.additional_constraints = 'each element: ' + ', '.join(lim)
    return d


def _plain(value):
    """Turn rclpy's array values into Python lists."""
    if hasattr(value, 'tolist'):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    return value


class Parameters:
    """
    Declare a node's parameters from its specs; validate every change.

    ``apply(new_values) -> None`` is called with the complete proposed set of values
    whenever a change passes validation; raising ValueError (or returning a string)
    refuses the change with that reason, and the old values stay.
    """

    def __init__(self, node, node_name, apply=None):
        self._node = node
        self._specs = {s.name: s for s in P.NODES[node_name]}
        self._apply = apply
        self.values = {}
        for s in self._specs.values():
            try:
                value = _plain(node.declare_parameter(s.name, s.default, descriptor(s)).value)
            except (InvalidParameterTypeException, InvalidParameterValueException) as e:
                # a start value of the wrong type or out of range: refuse it, keep running
                node.get_logger().error(f'invalid start value of {s.name}, using the default '
                                        f'{s.default!r}: {str(e)[:P.QUOTE * 2]}')
                value = _plain(node.declare_parameter(s.name, s.default, descriptor(s),
                                                      ignore_override=True).value)
            reason = P.validate(s, value)
            if reason:
                node.get_logger().error(f'invalid start value, using the default '
                                        f'{s.default!r}: {reason}')
                node.set_parameters([rclpy.parameter.Parameter(s.name, value=s.default)])
                value = s.default
            self.values[s.name] = value
        node.add_on_set_parameters_callback(self._on_set)

    def __getitem__(self, name):
        return self.values[name]

    def _on_set(self, changes):
        new = dict(self.values)
        for p in changes:
            spec = self._specs.get(p.name)
            if spec is None:          # e.g. use_sim_time: not ours
                continue
            value = _plain(p.value)
            if spec.kind is float and isinstance(value, int) and not isinstance(value, bool):
                value = float(value)
            reason = P.validate(spec, value)
            if reason:
                return self._refuse(reason)
            new[p.name] = value
        if new == self.values:
            return SetParametersResult(successful=True)
        if self._apply is not None:
            try:
                reason = self._apply(new)
            except ValueError as e:
                reason = str(e)
            if reason:
                return self._refuse(reason)
        self.values = new
        return SetParametersResult(successful=True)

    def _refuse(self, reason):
        self._node.get_logger().warning(f'parameter change refused: {reason}')
        return SetParametersResult(successful=False, reason=reason)


def stamp_seconds(stamp):
    """Return a builtin_interfaces/Time as float seconds (0.0 when unset)."""
    return stamp.sec + stamp.nanosec * 1e-9


def time_msg(t):
    """Return float seconds as a builtin_interfaces/Time."""
    from builtin_interfaces.msg import Time
    ns = int(round(t * 1e9))
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def image_header(msg, t):
    """
    Return the std_msgs/Header for the cues of image ``msg`` taken at ``t`` (s).

    Its stamp is the image's own when set (exact), else ``t`` (the node clock at arrival,
    as ImageInput uses), so every cue carries the time of the image it comes from.
    """
    from std_msgs.msg import Header
    stamp = msg.header.stamp
    if stamp.sec == 0 and stamp.nanosec == 0:
        stamp = time_msg(t)
    return Header(stamp=stamp, frame_id=msg.header.frame_id)


def cue_message(header, x, y, z):
    """Return a geometry_msgs/Vector3Stamped cue message (see delfly_avoid.topics)."""
    from geometry_msgs.msg import Vector3, Vector3Stamped
    return Vector3Stamped(header=header, vector=Vector3(x=float(x), y=float(y), z=float(z)))


class Stats:
    """Counters and timings a node reports on /diagnostics."""

    def __init__(self, clock=time.monotonic):
        self.counts = {}
        self._times = []
        self._window = []
        self._clock = clock

    def count(self, key, n=1):
        """Increase a counter."""
        self.counts[key] = self.counts.get(key, 0) + n

    def processed(self, seconds):
        """Record one processed item and its processing time."""
        self._times.append(seconds)
        self._window.append(self._clock())
        self.count('processed')

    def take_window(self):
        """Return (rate over the last second, mean ms, max ms) and reset the window."""
        now = self._clock()
        recent = [t for t in self._window if now - t <= 1.0]
        times = self._times
        self._window, self._times = recent, []
        if not times:
            return len(recent), float('nan'), float('nan')
        return len(recent), 1e3 * sum(times) / len(times), 1e3 * max(times)


class Diagnostics:
    """
    Publish a DiagnosticArray on /diagnostics at 1 Hz (steady clock).

    ``status()`` returns (level, message, {key: value}).
    """

    OK, WARN, ERROR, STALE = (DiagnosticStatus.OK, DiagnosticStatus.WARN,
                              DiagnosticStatus.ERROR, DiagnosticStatus.STALE)

    def __init__(self, node, status, period=1.0):
        self._node = node
        self._status = status
        self._pub = node.create_publisher(DiagnosticArray, '/diagnostics', 10)
        self._timer = node.create_timer(period, self.publish, clock=Clock(clock_type=STEADY))

    def publish(self):
        """Publish the current status once."""
        level, message, values = self._status()
        st = DiagnosticStatus(level=level, name=f'{self._node.get_fully_qualified_name()}',
                              message=message, hardware_id='delfly')
        st.values = [KeyValue(key=str(k), value=_fmt(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[st])
        msg.header.stamp = self._node.get_clock().now().to_msg()
        self._pub.publish(msg)


def _fmt(v):
    if isinstance(v, float):
        return 'nan' if math.isnan(v) else f'{v:.4g}'
    return str(v)


def throttled_error(node, text, period=5.0):
    """Log an error at most once per ``period`` seconds (steady clock)."""
    node.get_logger().error(text, throttle_duration_sec=period)


def run(node_factory, args=None):
    """
    Run one node: the Jazzy idiom (spin, ExternalShutdownException, try_shutdown).

    A node may define ``on_shutdown()``, called before the node is destroyed, also after
    SIGINT / SIGTERM (for example to hand the rudder back to the pilot).
    """
    rclpy.init(args=args)
    node = None
    try:
        node = node_factory()
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except RuntimeError:
        # SIGINT shuts the context down; a take that it interrupts can surface as a
        # RuntimeError from rclpy instead of ExternalShutdownException. That is the
        # shutdown, not a fault; while the context is still up, it is a real error.
        if rclpy.ok():
            raise
    finally:
        if node is not None:
            hook = getattr(node, 'on_shutdown', None)
            if hook is not None:
                hook()
            node.destroy_node()
        rclpy.try_shutdown()


class ImageInput:
    """
    Subscribe camera/image_raw (sensor-data QoS, newest frame only) and hand on gray frames.

    ``on_frame(gray, t, msg)`` gets a uint8 gray image and the frame time in seconds (the
    header stamp, or the node clock when the stamp is unset). With a RateGate, frames that
    are not due are skipped before they are converted. Bad frames are counted, logged
    (throttled) and dropped; the node keeps running.
    """

    def __init__(self, node, stats, on_frame, gate=None, topic=T.CAMERA):
        from sensor_msgs.msg import Image
        self._node, self._stats, self._on_frame, self.gate = node, stats, on_frame, gate
        self.sub = node.create_subscription(Image, topic, self._callback, sensor_qos())

    def _callback(self, msg):
        from ..images import ImageError, to_gray
        self._stats.count('frames_received')
        t = stamp_seconds(msg.header.stamp)
        if t == 0.0:
            t = self._node.get_clock().now().nanoseconds * 1e-9
        if self.gate is not None and not self.gate.due(t):
            self._stats.count('frames_skipped')
            return
        try:
            gray = to_gray(msg)
        except ImageError as e:
            self._stats.count('frames_bad')
            throttled_error(self._node, f'dropping bad image: {e}')
            return
        self._on_frame(gray, t, msg)
