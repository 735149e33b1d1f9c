# Copyright 2026 delfly_avoid developers
#
# Licensed under the Apache License, Version 2.0 (the "License");
# you may not use this file except in compliance with the License.
# You may obtain a copy of the License at
#
#     http://www.apache.org/licenses/LICENSE-2.0
#
# Unless required by applicable law or agreed to in writing, software
# distributed under the License is distributed on an "AS IS" BASIS,
# WITHOUT WARRANTIES OR CONDITIONS OF ANY KIND, either express or implied.
# See the License for the specific language governing permissions and
# limitations under the License.

"""
Test harness for real node processes, parameter services and rosbag2 bags.

* :class:`NodeProcess` starts an installed executable (what ``ros2 run`` starts) with
  ``--ros-args`` and stops it with SIGINT.
* :class:`RosTester` is an rclpy node of the test: publish, collect, wait, and the
  ``set_parameters`` / ``get_parameters`` service calls that ``ros2 param`` makes.
* :func:`write_bag` / :func:`replay_bag` write a rosbag2 bag with ``rosbags`` and replay
  it into topics, publishing ``/clock`` before each message for ``use_sim_time`` nodes.

The environment of every process comes from :func:`ros_env` (conftest.py sets a
per-run ROS_DOMAIN_ID and ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST).
"""

import os
import signal
import subprocess
import sys
import tempfile
import time

PKG = 'delfly_avoid'
SHM = '/dev/shm'
FASTDDS_SHM = ('fastrtps_', 'sem.fastrtps_')      # Fast DDS segments, ports, port mutexes


def fastdds_shm_files():
    """Return the names of Fast DDS's shared-memory files in /dev/shm."""
    try:
        return {n for n in os.listdir(SHM) if n.startswith(FASTDDS_SHM)}
    except OSError:
        return set()


def mapped_shm_files(pid='[0-9]*'):
    """Return the names of the Fast DDS files in /dev/shm that process ``pid`` (all) maps."""
    import glob
    names = set()
    for maps in glob.glob(f'/proc/{pid}/maps'):
        try:
            with open(maps, errors='replace') as f:
                for line in f:
                    k = line.find(SHM + '/')
                    if k >= 0:
                        name = line[k + len(SHM) + 1:].split()[0]
                        if name.startswith(FASTDDS_SHM):
                            names.add(name)
        except OSError:                       # the process ended meanwhile
            continue
    return names


def mappers(names):
    """Return {pid: command line} of the live processes that map any of these files."""
    import glob
    out = {}
    for maps in glob.glob('/proc/[0-9]*/maps'):
        pid = maps.split('/')[2]
        if mapped_shm_files(pid) & set(names):
            try:
                with open(f'/proc/{pid}/cmdline', 'rb') as f:
                    out[int(pid)] = f.read().replace(b'\0', b' ').decode(errors='replace')[:200]
            except OSError:
                continue
    return out


KILLED = set()      # Fast DDS files of processes the tests killed, not yet removed


def kill_and_clean(proc):
    """
    SIGKILL a process the test started and remove the shared memory it leaves, only that.

    A process killed so cannot unlink its Fast DDS files, and nothing else does. Only the
    files proven to be its own are removed: those it had mapped just before the kill (its
    segment and its ports; the ports carry this run's domain in their number), and only
    once no live process maps them (its peers map them until they stop: conftest.py
    sweeps after every test), with their lock (``_el``) and mutex (``sem.*_mutex``)
    companions. A lock file never shows in /proc/*/maps, so "no process maps it" alone
    would also take the lock files of live processes elsewhere (their discovery then
    fails); files of other processes and other domains are never touched. Returns the
    names removed now.
    """
    KILLED.update(mapped_shm_files(proc.pid))
    proc.kill()
    proc.wait()
    return sweep_killed()


def sweep_killed():
    """Remove the killed processes' files that no live process maps now; return them."""
    removed = []
    for name in sorted(KILLED - mapped_shm_files()):
        KILLED.discard(name)
        for companion in (name, f'{name}_el', f'sem.{name}_mutex'):
            try:
                os.unlink(os.path.join(SHM, companion))
                removed.append(companion)
            except OSError:
                pass
    return removed


def ros_env(extra=None):
    """Return the environment for a child process: loopback discovery, this run's domain."""
    env = dict(os.environ)
    env['ROS_AUTOMATIC_DISCOVERY_RANGE'] = 'LOCALHOST'
    assert 'ROS_DOMAIN_ID' in env, 'conftest.py sets a per-run ROS_DOMAIN_ID'
    env['PYTHONUNBUFFERED'] = '1'
    env['MAVLINK20'] = '1'
    env.update(extra or {})
    return env


def exe_path(name):
    """Return install/<pkg>/lib/<pkg>/<name>, exactly the file ``ros2 run`` starts."""
    from ament_index_python.packages import get_package_prefix
    path = os.path.join(get_package_prefix(PKG), 'lib', PKG, name)
    if not os.access(path, os.X_OK):
        raise FileNotFoundError(f'{path} is not an installed executable: run `make setup`')
    return path


def _param_arg(name, value):
    if isinstance(value, bool):
        text = 'true' if value else 'false'
    elif isinstance(value, (list, tuple)):
        text = '[' + ','.join(repr(v) for v in value) + ']'
    elif isinstance(value, str):
        text = value if value else "''"
    else:
        text = repr(value)
    return ['-p', f'{name}:={text}']


class NodeProcess:
    """One node executable as a real process."""

    def __init__(self, exe, params=None, remaps=None, args=(), name=None, env=None,
                 namespace=None, params_file=None, process_group=None):
        cmd = [exe_path(exe), *args, '--ros-args']
        if name:
            cmd += ['-r', f'__node:={name}']
        if namespace:
            cmd += ['-r', f'__ns:={namespace}']
        if params_file:
            cmd += ['--params-file', params_file]
        for k, v in (remaps or {}).items():
            cmd += ['-r', f'{k}:={v}']
        for k, v in (params or {}).items():
            cmd += _param_arg(k, v)
        self.cmd = cmd
        self.log = tempfile.NamedTemporaryFile('w+', prefix=f'{exe}-', suffix='.log',
                                               delete=False)
        # a session of its own, or the given process group (as ``ros2 launch`` starts a
        # system: one group that a terminal's Ctrl-C signals as a whole)
        group = {'start_new_session': True} if process_group is None else \
            {'process_group': process_group}
        self.proc = subprocess.Popen(cmd, stdout=self.log, stderr=subprocess.STDOUT,
                                     env=ros_env(env), **group)

    def alive(self):
        """Return True while the process runs."""
        return self.proc.poll() is None

    def output(self):
        """Return everything the process printed so far."""
        with open(self.log.name, encoding='utf-8', errors='replace') as f:
            return f.read()

    def stop(self, sig=signal.SIGINT, timeout=10.0):
        """Send a signal and wait; return the exit code (killed after timeout)."""
        if self.proc.poll() is None:
            if sig == signal.SIGKILL:
                return self.kill()
            self.proc.send_signal(sig)
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                self.kill()
        return self.proc.returncode

    def kill(self):
        """SIGKILL it and remove the shared memory it leaves (:func:`kill_and_clean`)."""
        if self.proc.poll() is None:
            kill_and_clean(self.proc)
        return self.proc.returncode

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.stop()
        try:
            os.unlink(self.log.name)
        except OSError:
            pass


class Collector:
    """Messages received on one topic, with receipt times (steady and ROS clock)."""

    def __init__(self):
        self.msgs, self.times = [], []

    def values(self):
        """Return the ``data`` field of every message (``vector.x`` of a cue message)."""
        return [m.vector.x if hasattr(m, 'vector') else m.data for m in self.msgs]

    def vectors(self):
        """Return (x, y, z) of every cue message (geometry_msgs/Vector3Stamped)."""
        return [(m.vector.x, m.vector.y, m.vector.z) for m in self.msgs]

    def __len__(self):
        return len(self.msgs)


class RosTester:
    """The test's own rclpy node, in a context of its own."""

    def __init__(self, name='tester', use_sim_time=False):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.rclpy = rclpy
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(f'{name}_{os.getpid()}', context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self._pubs = {}

    def close(self):
        """Destroy the node and shut the context down."""
        self.executor.shutdown()
        self.node.destroy_node()
        self.rclpy.try_shutdown(context=self.context)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    def now(self):
        """Return the tester node's clock (s)."""
        return self.node.get_clock().now().nanoseconds * 1e-9

    def spin(self, seconds):
        """Process callbacks for a while."""
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=min(0.01, max(0.0, end - time.monotonic())))

    def wait_for(self, predicate, timeout=10.0):
        """Spin until predicate() is true; return whether it became true."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def until(self, action, predicate, timeout=20.0, period=0.2):
        """
        Repeat ``action()`` every ``period`` s until ``predicate()`` holds; return whether it did.

        The way to reach a node over a topic that may not be matched yet: a message sent
        before the receiving node's subscription has matched our publisher (or before its
        publisher has matched our subscription) is lost, best effort or not, so the first
        message is resent until the node's answer is seen, instead of assuming delivery.
        """
        end = time.monotonic() + timeout
        while True:
            action()
            if self.wait_for(predicate, max(0.0, min(period, end - time.monotonic()))):
                return True
            if time.monotonic() >= end:
                return False

    def publisher(self, topic, msg_type, qos=10):
        """
        Return (and cache) a publisher.

        The cache key is the resolved name (the tester is in the root namespace), so
        ``camera/image_raw`` and ``/camera/image_raw`` (a bag's topic) are one publisher:
        the one a probe has shown to be matched. A second publisher on the same topic
        would have to be matched anew, and its first message could be lost.
        """
        key = (topic if topic.startswith('/') else '/' + topic, msg_type)
        if key not in self._pubs:
            pub = self.node.create_publisher(msg_type, key[0], qos)
            # a message sent before the new publisher is matched is lost (best effort):
            # wait until it is matched with every subscription the graph knows of
            self.wait_for(lambda: pub.get_subscription_count() >=
                          self.node.count_subscribers(topic), 3.0)
            self._pubs[key] = pub
        return self._pubs[key]

    def publish(self, topic, msg, qos=10):
        """Publish one message."""
        self.publisher(topic, type(msg), qos).publish(msg)

    def collect(self, topic, msg_type, qos=10):
        """Subscribe and return a Collector that fills while the tester spins."""
        c = Collector()

        def cb(msg):
            c.msgs.append(msg)
            c.times.append(time.monotonic())
        c.sub = self.node.create_subscription(msg_type, topic, cb, qos)
        return c

    def wait_for_subscribers(self, topic, count=1, timeout=15.0):
        """Wait until a topic has subscribers (discovery done)."""
        return self.wait_for(lambda: self.node.count_subscribers(topic) >= count, timeout)

    def wait_for_publishers(self, topic, count=1, timeout=15.0):
        """Wait until a topic has publishers."""
        return self.wait_for(lambda: self.node.count_publishers(topic) >= count, timeout)

    def _call(self, srv_type, name, request, timeout=10.0, resend=2.5):
        """
        Call a parameter service; the request goes again every ``resend`` s unanswered.

        A service is "available" once the client has matched the server's request reader,
        and the server may not yet have matched the client's reply reader: the first reply
        can then be lost (a DDS discovery race). The parameter services' requests are
        idempotent, so the call is repeated, and the first reply that comes is taken.
        """
        client = self.node.create_client(srv_type, name)
        try:
            if not client.wait_for_service(timeout_sec=timeout):
                raise TimeoutError(f'service {name} not available')
            future = self.answered(client, request, timeout, resend)
            if future is None:
                raise TimeoutError(f'service {name} did not answer')
            return future.result()
        finally:
            self.node.destroy_client(client)

    def answered(self, client, request, timeout=10.0, resend=2.5):
        """Send an idempotent request every ``resend`` s; return the first answered future."""
        futures = []
        if not self.until(lambda: futures.append(client.call_async(request)),
                          lambda: any(f.done() for f in futures), timeout, resend):
            return None
        return next(f for f in futures if f.done())

    def set_parameters(self, node_name, values):
        """Call NODE/set_parameters as ``ros2 param set`` does; return [(ok, reason)]."""
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        req = SetParameters.Request()
        req.parameters = [Parameter(k, value=v).to_parameter_msg() for k, v in values.items()]
        res = self._call(SetParameters, f'{node_name}/set_parameters', req)
        return [(r.successful, r.reason) for r in res.results]

    def get_parameters(self, node_name, names):
        """Call NODE/get_parameters as ``ros2 param get`` does; return {name: value}."""
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        req = GetParameters.Request(names=list(names))
        res = self._call(GetParameters, f'{node_name}/get_parameters', req)
        out = {}
        for n, v in zip(names, res.values):
            val = parameter_value_to_python(v)
            out[n] = val.tolist() if hasattr(val, 'tolist') else (
                list(val) if isinstance(val, (tuple,)) else val)
        return out


def write_bag(path, messages, storage='mcap'):
    """Write (topic, t_ns, rclpy message) items into a rosbag2 bag with ``rosbags``."""
    from rclpy.serialization import serialize_message
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import get_typestore, Stores
    ts = get_typestore(Stores.ROS2_JAZZY)
    plugin = StoragePlugin.MCAP if storage == 'mcap' else StoragePlugin.SQLITE3
    conns = {}
    with Writer(path, version=9, storage_plugin=plugin) as w:
        for topic, t_ns, msg in messages:
            mt = type(msg)
            typename = f'{mt.__module__.split(".")[0]}/msg/{mt.__name__}'
            if topic not in conns:
                conns[topic] = w.add_connection(topic, typename, typestore=ts)
            w.write(conns[topic], int(t_ns), serialize_message(msg))
    return path


def read_bag(path):
    """Yield (topic, t_ns, rclpy message) from a rosbag2 bag."""
    from delfly_avoid.topics import message_class
    from rclpy.serialization import deserialize_message
    from rosbags.rosbag2 import Reader
    with Reader(path) as r:
        types = {}
        for conn, t_ns, raw in r.messages():
            if conn.msgtype not in types:
                types[conn.msgtype] = message_class(conn.msgtype)
            yield conn.topic, t_ns, deserialize_message(raw, types[conn.msgtype])


def replay_bag(tester, path, pace=None, after_each=None):
    """
    Replay a bag: /clock (bag time) before each message, then the message.

    ``pace`` (s) sleeps-while-spinning between messages; ``after_each(k)`` may instead
    spin until the nodes under test have answered message k (lock-step replay).
    """
    from rosgraph_msgs.msg import Clock
    from sensor_msgs.msg import CompressedImage, Image
    from rclpy.qos import qos_profile_sensor_data
    k = 0
    for topic, t_ns, msg in read_bag(path):
        clock = Clock()
        clock.clock.sec, clock.clock.nanosec = divmod(int(t_ns), 10 ** 9)
        tester.publish('/clock', clock)
        qos = qos_profile_sensor_data if isinstance(msg, (Image, CompressedImage)) else 10
        tester.publish(topic, msg, qos)
        if after_each is not None:
            after_each(k)
        elif pace:
            tester.spin(pace)
        k += 1
    return k


PROBE_DT = 0.05


def diagnostic_values(collector, node_name, since=0.0):
    """
    Yield the {key: value} of each /diagnostics status of a node received after since.

    ``node_name`` is a node's name (in any namespace) or, with a leading /, its fully
    qualified name.
    """
    for t, msg in zip(collector.times, collector.msgs):
        if t >= since:
            for st in msg.status:
                name = st.name if node_name.startswith('/') else st.name.rsplit('/', 1)[-1]
                if name == node_name:
                    yield {kv.key: kv.value for kv in st.values}


# s: a report counts as "after the last probe" this long after it was sent. A probe that a
# node's rate gate skips gets no answer, so only time says it has arrived; on a loaded
# machine one was seen to arrive after a report sent 0.2 s later (received 62 of 61 frames)
PROBE_SETTLE = 1.0


def probe_image_nodes(tester, answers, topic='camera/image_raw', timeout=20.0,
                      compressed=False):
    """
    Send probe frames until image nodes are ready; return each one's settled diagnostics.

    ``answers`` maps node name -> a function giving how many frames the test has seen
    answered. A node is ready when its sensor-data subscription has matched our publisher
    *and* its output has reached our collectors, which only an answer shows, so probes are
    resent until every node has answered one. Then the test waits for each node's
    /diagnostics to report as many processed frames as answers arrived, in a report sent
    ``PROBE_SETTLE`` s after the last probe, so that no late probe or answer to one can mix
    with the test's own.
    An answer published before our reader had matched the node's writer never arrives; then
    the node counts more frames than arrived, and the count is taken as settled once two
    reports agree and no answer has come for a second.

    The probes are uniform gray frames stamped 0.05, 0.10, ... s (at most ~20 s of them):
    the optic-flow core finds no features in them (no estimate, no yaw sample), and the
    test's own frames, stamped 10 s or later, come after a gap that restarts tracking and
    the rate gate, as for a fresh node. ``compressed``: the probes are PNG
    sensor_msgs/CompressedImage on ``topic`` (a node with image_transport compressed).
    """
    import numpy as np
    from diagnostic_msgs.msg import DiagnosticArray
    from rclpy.qos import qos_profile_sensor_data
    diag = tester.collect('/diagnostics', DiagnosticArray)
    blank = np.full((120, 160), 128, np.uint8)
    sent = []

    def probe():
        sent.append(time.monotonic())
        t = PROBE_DT * len(sent)
        msg = compressed_msg(blank, t, 'png') if compressed else image_msg(blank, t)
        tester.publish(topic, msg, qos_profile_sensor_data)
    try:
        assert tester.until(probe, lambda: all(f() > 0 for f in answers.values()), timeout), \
            f'no answer to {len(sent)} probe frames'

        reports = {}
        seen = {}                       # name -> (answers, since when unchanged)

        def settled(name):
            got = list(diagnostic_values(diag, name, since=sent[-1] + PROBE_SETTLE))
            n = answers[name]()
            for v in got:
                if int(v.get('frames_processed', -1)) == n:
                    reports[name] = v
                    return True
            # an answer sent before our reader had matched the node's writer is lost for
            # good: then the count processed stops moving and stays above the answers
            if seen.get(name, (None,))[0] != n:
                seen[name] = (n, time.monotonic())
            counts = [int(v.get('frames_processed', -1)) for v in got]
            if len(counts) >= 2 and counts[-1] == counts[-2] > n and \
                    time.monotonic() - seen[name][1] >= 1.0:
                reports[name] = got[-1]
                return True
            return False
        for name in answers:
            assert tester.wait_for(lambda: settled(name), timeout), (
                f'{name}: /diagnostics never matched the answers: {answers[name]()} '
                f'answers, {len(sent)} probes, frames_processed in the reports since: ' +
                str([v.get('frames_processed') for v in
                     diagnostic_values(diag, name, since=sent[-1] + PROBE_SETTLE)]))
    finally:
        tester.node.destroy_subscription(diag.sub)
    return reports


def compressed_msg(gray, t, kind='jpeg', frame_id='camera'):
    """Build a sensor_msgs/CompressedImage of a gray array at time t (s), as image_transport."""
    from delfly_avoid.nodes.messages import time_msg
    from delfly_avoid.vision.images import to_compressed
    from sensor_msgs.msg import CompressedImage
    fmt, data = to_compressed(gray, kind)
    msg = CompressedImage(format=fmt, data=data)
    msg.header.stamp, msg.header.frame_id = time_msg(t), frame_id
    return msg


def image_msg(gray, t, encoding='mono8', frame_id='camera'):
    """Build a sensor_msgs/Image from a gray array at time t (s)."""
    from sensor_msgs.msg import Image
    from delfly_avoid.vision.images import fill_image_msg
    from delfly_avoid.nodes.messages import time_msg
    return fill_image_msg(Image(), gray, encoding, time_msg(t), frame_id)


def cue_msg(t, x, y=0.0, z=0.0):
    """Build a cue message (geometry_msgs/Vector3Stamped) stamped t (s)."""
    from std_msgs.msg import Header
    from delfly_avoid.nodes.messages import cue_message, time_msg
    return cue_message(Header(stamp=time_msg(t)), x, y, z)


SENTINEL = r"""
import sys, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('delfly_test_sentinel')
pub = node.create_publisher(String, 'sentinel', 10)
node.create_timer(0.2, lambda: pub.publish(String(data='alive')))
print('ready', flush=True)
try:
    rclpy.spin(node)
except BaseException:
    pass
"""
PROBE = r"""
import sys, time, rclpy
from std_msgs.msg import String
rclpy.init()
node = rclpy.create_node('delfly_test_probe')
got = []
node.create_subscription(String, 'sentinel', got.append, 10)
end = time.monotonic() + float(sys.argv[1])
while not got and time.monotonic() < end:
    rclpy.spin_once(node, timeout_sec=0.1)
sys.exit(0 if got else 1)
"""


class Sentinel:
    """
    A live ROS node outside the tests: another domain, Fast DDS's default transports.

    It stands for a ground station running on the same machine as a test run: started
    before the first test, it must keep its shared-memory files and stay discoverable
    to the last (test_zz_shared_memory.py), whatever the tests start and kill.
    """

    def __init__(self):
        self.domain = str(int(os.environ['ROS_DOMAIN_ID']) % 101 + 1)
        self.env = dict(os.environ, ROS_DOMAIN_ID=self.domain,
                        ROS_AUTOMATIC_DISCOVERY_RANGE='LOCALHOST')
        before = fastdds_shm_files()
        self.proc = subprocess.Popen([sys.executable, '-c', SENTINEL], env=self.env,
                                     stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                     text=True)
        self.ready = self.proc.stdout.readline().strip() == 'ready'
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline and not fastdds_shm_files() - before:
            time.sleep(0.05)
        self.files = fastdds_shm_files() - before

    def discoverable(self, timeout=30.0):
        """Return True when a new node in its domain receives its messages."""
        probe = subprocess.run([sys.executable, '-c', PROBE, str(timeout)], env=self.env,
                               capture_output=True, timeout=timeout + 30)
        return probe.returncode == 0

    def stop(self):
        """SIGINT it and wait: it removes its own files."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGINT)
            try:
                self.proc.wait(10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()


def paper_params(**values):
    """Return rudder_controller parameters: the paper policy's own names under ``paper.``."""
    from delfly_avoid.control import paper
    own = {p.name for p in paper.PARAMS}
    return {(f'paper.{k}' if k in own else k): v for k, v in values.items()}
