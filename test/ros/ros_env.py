# Copyright 2026 snake_robot contributors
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

"""What the ROS integration tests share: the skip reason, ros2 CLI calls, a listener."""

import importlib.util
import os
import shutil
import subprocess
import threading
import time

OK_EXIT_CODES = [0]
# Output that must never appear when a launch runs and is stopped with Ctrl-C.
BAD_OUTPUT = ('Traceback', 'RCLError', 'process has died', 'context is invalid',
              'failed to initialize wait set', 'KeyboardInterrupt',
              # config/*.yaml and the launch files give no node a parameter it lacks
              'unknown parameter',
              # robot_state_publisher on a root link with an inertia (base_link has none)
              'KDL does not support a root link with an inertia')


def ros_missing():
    """Return why the ROS integration tests cannot run here, or '' if they can."""
    for module in ('rclpy', 'launch', 'launch_ros', 'launch_testing', 'tf2_ros',
                   'ament_index_python'):
        if importlib.util.find_spec(module) is None:
            return (f'{module} is not importable: these tests need a sourced ROS 2 Jazzy '
                    '(make test-ros builds the package and runs them)')
    from ament_index_python.packages import get_package_share_directory, PackageNotFoundError
    try:
        get_package_share_directory('snake_robot')
    except PackageNotFoundError:
        return ('snake_robot is not installed in the sourced workspace (make test-ros '
                'builds it with colcon and runs these tests)')
    if shutil.which('ros2') is None:
        return 'the ros2 command is not on PATH (source /opt/ros/jazzy/setup.bash)'
    return ''


def launch_file(name):
    """Return the installed path of launch/<name>."""
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory('snake_robot'), 'launch', name)


def share_file(*parts):
    """Return the installed path of share/snake_robot/<parts>."""
    from ament_index_python.packages import get_package_share_directory
    return os.path.join(get_package_share_directory('snake_robot'), *parts)


def ros2(*args, timeout=60.0, check=True, retries=0):
    """
    Run `ros2 args...` and return its CompletedProcess (text); assert rc 0 if check.

    retries: for idempotent service calls (param describe / set, lifecycle get), run it
    again when it hangs (Fast DDS can lose the response to a client it has only just
    matched, and the CLI then waits for ever) or says 'Node not found' (a CLI without the
    daemon that has not discovered the node yet: it sent nothing).
    """
    for _attempt in range(retries):
        try:
            r = subprocess.run(['ros2', *args], capture_output=True, text=True,
                               timeout=timeout)
        except subprocess.TimeoutExpired:
            continue
        if 'Node not found' not in r.stdout + r.stderr:
            break
    else:
        r = subprocess.run(['ros2', *args], capture_output=True, text=True, timeout=timeout)
    if check:
        assert r.returncode == 0, f'ros2 {" ".join(args)}: {r.returncode}\n{r.stdout}{r.stderr}'
    return r


def start(*cmd, log_path):
    """Start cmd in its own process group (stopped with stop()); output to log_path."""
    log = open(log_path, 'w')
    proc = subprocess.Popen(list(cmd), stdout=log, stderr=subprocess.STDOUT,
                            start_new_session=True)
    proc.log_path = log_path
    proc.log_file = log
    return proc


def stop(proc, timeout=20.0):
    """SIGINT proc's process group (as Ctrl-C in a terminal); return (exit code, output)."""
    import signal
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
    try:
        rc = proc.wait(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        rc = proc.wait()
    proc.log_file.close()
    with open(proc.log_path) as f:
        return rc, f.read()


class Listener:
    """A node of the test's own, spun on a thread: subscribe, publish, wait for conditions."""

    def __init__(self, name='test_listener'):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.lock = threading.RLock()    # wait_for holds it around predicates that take it too
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, daemon=True)
        self._thread.start()

    def _spin(self):
        while not self._stop.is_set():
            self.executor.spin_once(timeout_sec=0.05)

    def listen(self, msg_type, topic, qos=None):
        """Subscribe; return the list the (wall time of arrival, message) pairs go to."""
        from rclpy.qos import QoSProfile
        got = []

        def on_msg(msg):
            with self.lock:
                got.append((time.monotonic(), msg))
        self.node.create_subscription(msg_type, topic, on_msg, qos or QoSProfile(depth=50))
        return got

    def wait_for_nodes(self, namespace, names, timeout_s=60.0):
        """Wait until every node of names runs in namespace; returns True, or what runs."""
        def up():
            running = {n for n, ns in self.node.get_node_names_and_namespaces()
                       if ns == namespace}
            return set(names) <= running
        return self.wait_for(up, timeout_s) or self.node.get_node_names_and_namespaces()

    def wait_for(self, predicate, timeout_s):
        """Wait until predicate() is true or timeout_s passes; returns predicate()."""
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            with self.lock:
                if predicate():
                    return True
            time.sleep(0.05)
        with self.lock:
            return bool(predicate())

    def call(self, client, request, what, timeout_s=10.0, attempts=3):
        """
        Call a service as `ros2 service call` would; return its response.

        Again if no response comes within timeout_s (Fast DDS can lose one: for idempotent
        calls only); AssertionError naming what after attempts calls without one.
        """
        assert client.wait_for_service(timeout_sec=30.0), f'{what}: no such service'
        for _attempt in range(attempts):
            future = client.call_async(request)
            if self.wait_for(future.done, timeout_s):
                return future.result()
            future.cancel()
        raise AssertionError(f'{what} did not answer')

    def wait_for_left_steering(self, commands, timeout_s=10.0):
        """
        Wait until the gait/command (arrival, msg) pairs in commands steer left; return gammas.

        Left: some gamma above 0.02 rad and their sum positive (the seek's turn grows over
        its first commands; on balance it steers toward a can to the left). AssertionError
        with the last 20 gammas if it does not within timeout_s.
        """
        def gammas():
            # No lock: wait_for holds it while it calls the predicate.
            return [dict(zip(m.name, m.position))['gamma'] for _t, m in list(commands)]
        steering = self.wait_for(lambda: max(gammas()) > 0.02 and sum(gammas()) > 0.0,
                                 timeout_s)
        with self.lock:
            values = gammas()
        assert steering, f'not steering left: last gammas {values[-20:]}'
        return values

    def close(self):
        import rclpy
        self._stop.set()
        self._thread.join(2.0)
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)


def stamp_s(msg):
    """Return msg.header.stamp in seconds."""
    return msg.header.stamp.sec + msg.header.stamp.nanosec * 1e-9


def stamp_rate_hz(pairs):
    """Return the publish rate from the header stamps of (arrival, msg) pairs (sim time)."""
    stamps = [stamp_s(m) for _t, m in pairs]
    if len(stamps) < 3 or stamps[-1] <= stamps[0]:
        return 0.0
    return (len(stamps) - 1) / (stamps[-1] - stamps[0])


def best_effort(depth=1000):
    """Sensor-data QoS (best effort) with a deep queue: a slow test thread drops nothing."""
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    return QoSProfile(depth=depth, history=HistoryPolicy.KEEP_LAST,
                      reliability=ReliabilityPolicy.BEST_EFFORT)


def assert_clean_exit(proc_info, proc_output, testcase):
    """Every process of the launch exited 0 and none printed BAD_OUTPUT."""
    import launch_testing.asserts
    launch_testing.asserts.assertExitCodes(proc_info, allowable_exit_codes=OK_EXIT_CODES)
    for process in proc_info.process_names():
        try:
            events = proc_output[process]
        except KeyError:   # printed nothing
            events = []
        text = ''.join(o.text.decode(errors='replace') for o in events)
        for bad in BAD_OUTPUT:
            testcase.assertNotIn(bad, text, f'{process} printed {bad!r}:\n{text[-3000:]}')
