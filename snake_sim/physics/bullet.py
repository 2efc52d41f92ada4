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
pybullet and its BulletClient, imported without the banner pybullet prints.

pybullet's C extension prints 'pybullet build time: <date>' (on standard error, with C's
stdio, not through Python's sys.stderr) when it is imported: in every command's output
and every node's log. Here it is imported once with file descriptors 1 and 2 pointed at
/dev/null (C's buffers flushed before they are given back); an import error still reaches
the caller as an exception. Everything else imports pybullet from here.
"""

import ctypes
import os
import sys


def _import():
    import pybullet
    from pybullet_utils import bullet_client
    return pybullet, bullet_client


def _import_quietly():
    try:
        sys.stdout.flush()
        sys.stderr.flush()
        saved = [(fd, os.dup(fd)) for fd in (1, 2)]
    except (OSError, ValueError, AttributeError):   # no standard streams to protect
        return _import()
    try:
        null = os.open(os.devnull, os.O_WRONLY)
        for fd, _ in saved:
            os.dup2(null, fd)
        os.close(null)
        modules = _import()
        try:
            ctypes.CDLL(None).fflush(None)   # anything left in C's buffers
        except (OSError, AttributeError):
            pass
    finally:
        for fd, copy in saved:
            os.dup2(copy, fd)
            os.close(copy)
    return modules


pybullet, bullet_client = _import_quietly()
