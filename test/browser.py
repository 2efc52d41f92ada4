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

"""
Open a page in headless Chromium as a person would, through the DevTools protocol.

    with Browser(tmp_path) as b:
        page = b.open_page('file:///.../index.html')
        page.evaluate('document.title'); page.errors; page.screenshot(path)

Debian's `chromium` (tools/bootstrap.sh test installs it); chromium_path() is None where it
is missing, and the tests skip with that reason. The protocol is spoken over a websocket
(websocket-client); nothing is downloaded. Errors are everything the page would show in
its console: console.error calls, uncaught exceptions, and the browser's own log entries
of level error (a file that does not load, a video it cannot decode).
"""

import base64
import itertools
import json
import os
import shutil
import subprocess
import tempfile
import time

FLAGS = ('--headless', '--no-sandbox', '--disable-gpu', '--disable-quic', '--no-first-run',
         '--disable-background-networking', '--disable-component-update', '--disable-sync',
         '--mute-audio', '--autoplay-policy=no-user-gesture-required')


def chromium_path():
    """Return the Chromium executable, or None."""
    for name in ('chromium', 'chromium-browser'):
        path = shutil.which(name)
        if path:
            return path
    return None


class Page:
    """One tab: evaluate script, collect the console's errors, take screenshots."""

    def __init__(self, ws):
        self._ws = ws
        self._ids = itertools.count(1)
        self.errors = []
        self.events = []

    def call(self, method, timeout_s=30.0, **params):
        """Send a DevTools command and return its result (raise RuntimeError on an error)."""
        msg_id = next(self._ids)
        self._ws.send(json.dumps({'id': msg_id, 'method': method, 'params': params}))
        deadline = time.monotonic() + timeout_s
        while True:
            self._ws.settimeout(max(0.1, deadline - time.monotonic()))
            msg = json.loads(self._ws.recv())
            if msg.get('id') == msg_id:
                if 'error' in msg:
                    raise RuntimeError(f'{method}: {msg["error"]}')
                return msg.get('result', {})
            self._event(msg)
            if time.monotonic() > deadline:
                raise TimeoutError(f'{method}: no answer in {timeout_s:g} s')

    def _event(self, msg):
        method = msg.get('method', '')
        p = msg.get('params', {})
        self.events.append(method)
        if method == 'Runtime.consoleAPICalled' and p.get('type') in ('error', 'assert'):
            self.errors.append('console: ' + ' '.join(str(a.get('value', a.get('description')))
                                                      for a in p.get('args', [])))
        elif method == 'Runtime.exceptionThrown':
            self.errors.append('exception: ' + str(p.get('exceptionDetails', {}).get('text')))
        elif method == 'Log.entryAdded' and p.get('entry', {}).get('level') == 'error':
            e = p['entry']
            self.errors.append(f'{e.get("source")}: {e.get("text")} {e.get("url", "")}')

    def pump(self, seconds):
        """Read events for seconds (the console's errors arrive as events)."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            self._ws.settimeout(max(0.05, deadline - time.monotonic()))
            try:
                self._event(json.loads(self._ws.recv()))
            except Exception as e:   # websocket timeout: nothing more arrived
                if 'timed out' not in str(e).lower() and type(e).__name__ != \
                        'WebSocketTimeoutException':
                    raise
                return

    def evaluate(self, expression, timeout_s=30.0):
        """Return the value of a JavaScript expression (promises awaited)."""
        r = self.call('Runtime.evaluate', timeout_s, expression=expression,
                      returnByValue=True, awaitPromise=True)
        if 'exceptionDetails' in r:
            raise RuntimeError(f'{expression}: {r["exceptionDetails"].get("text")}')
        return r['result'].get('value')

    def wait_for(self, expression, timeout_s=30.0):
        """Poll a JavaScript expression until it is truthy; return its value (or the last)."""
        deadline = time.monotonic() + timeout_s
        value = None
        while time.monotonic() < deadline:
            value = self.evaluate(expression)
            if value:
                return value
            self.pump(0.2)
        return value

    def screenshot(self, path, width=1200):
        """Save a PNG of the whole page (its full height) to path."""
        height = int(self.evaluate('document.documentElement.scrollHeight'))
        self.call('Emulation.setDeviceMetricsOverride', width=width, height=height,
                  deviceScaleFactor=1, mobile=False)
        shot = self.call('Page.captureScreenshot', 60.0, format='png',
                         captureBeyondViewport=True)
        with open(path, 'wb') as f:
            f.write(base64.b64decode(shot['data']))
        return path


class Browser:
    """Headless Chromium with a fresh profile, its DevTools on a port of its own."""

    def __init__(self, workdir=None):
        self.path = chromium_path()
        if self.path is None:
            raise FileNotFoundError('no chromium on PATH (Debian: apt-get install chromium)')
        self.profile = tempfile.mkdtemp(prefix='chromium-profile-', dir=workdir)
        self.proc = None
        self._sockets = []

    def __enter__(self):
        self.proc = subprocess.Popen(
            [self.path, *FLAGS, f'--user-data-dir={self.profile}', '--remote-debugging-port=0',
             '--remote-allow-origins=*', 'about:blank'],
            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, stdin=subprocess.DEVNULL)
        port_file = os.path.join(self.profile, 'DevToolsActivePort')
        deadline = time.monotonic() + 60.0
        while not os.path.exists(port_file) or os.path.getsize(port_file) == 0:
            if self.proc.poll() is not None or time.monotonic() > deadline:
                self.close()
                raise RuntimeError('chromium did not start its DevTools endpoint')
            time.sleep(0.1)
        with open(port_file) as f:
            self.port = int(f.readline())
        return self

    def __exit__(self, *exc):
        self.close()

    def open_page(self, url, timeout_s=60.0):
        """Open url in a new tab and return its Page once it has loaded."""
        import urllib.request
        import websocket
        req = urllib.request.Request(f'http://127.0.0.1:{self.port}/json/new?about:blank',
                                     method='PUT')
        with urllib.request.urlopen(req, timeout=30) as r:
            target = json.loads(r.read())
        ws = websocket.create_connection(target['webSocketDebuggerUrl'], timeout=30,
                                         suppress_origin=True)
        self._sockets.append(ws)
        page = Page(ws)
        for domain in ('Page', 'Runtime', 'Log'):
            page.call(f'{domain}.enable')
        page.call('Page.navigate', url=url)
        page.wait_for('document.readyState === "complete"', timeout_s)
        page.pump(0.5)
        return page

    def close(self):
        """Stop the browser and remove its profile."""
        for ws in self._sockets:
            try:
                ws.close()
            except Exception:   # already gone with the browser
                pass
        if self.proc is not None and self.proc.poll() is None:
            self.proc.terminate()
            try:
                self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait(timeout=10)
        shutil.rmtree(self.profile, ignore_errors=True)
