"""A real PostgreSQL server for a test: initdb into a temporary folder, pg_ctl start on a free
localhost port, one database, pg_ctl stop at the end. As root, the server runs as ``nobody``
(PostgreSQL refuses to run as root)."""

from __future__ import annotations

import contextlib
import os
import pwd
import shutil
import socket
import subprocess
import tempfile
from collections.abc import Iterator

import pytest

SERVER_TIMEOUT = 120  # seconds for initdb, start and stop, each


def _free_port() -> int:
    with socket.socket() as probe:
        probe.bind(("localhost", 0))
        return probe.getsockname()[1]


def _run(command: list[str]) -> None:
    done = subprocess.run(command, capture_output=True, text=True, timeout=SERVER_TIMEOUT, check=False)
    if done.returncode != 0:
        raise RuntimeError(f"{' '.join(command)} failed ({done.returncode}): {done.stderr[-2000:]}")


@contextlib.contextmanager
def postgres_database(name: str = "optuna") -> Iterator[str]:
    """A running server with database ``name``; yields its SQLAlchemy URL."""
    initdb, pg_ctl = shutil.which("initdb"), shutil.which("pg_ctl")
    if initdb is None or pg_ctl is None:
        pytest.skip("PostgreSQL's initdb and pg_ctl are not on PATH")
    folder = tempfile.mkdtemp(prefix="sb3-pushgrasp-pg-")
    data, port = os.path.join(folder, "data"), _free_port()
    as_user: list[str] = []
    if os.geteuid() == 0:
        nobody = pwd.getpwnam("nobody")
        os.chown(folder, nobody.pw_uid, nobody.pw_gid)
        as_user = ["setpriv", f"--reuid={nobody.pw_uid}", f"--regid={nobody.pw_gid}", "--clear-groups"]
    started = False
    try:
        _run([*as_user, initdb, "-D", data, "-U", "postgres", "--auth=trust", "-E", "UTF8"])
        _run([*as_user, pg_ctl, "-D", data, "-l", os.path.join(folder, "server.log"), "-w", "-t", str(SERVER_TIMEOUT),
              "-o", f"-p {port} -k {folder} -c listen_addresses=localhost", "start"])
        started = True
        import psycopg2

        connection = psycopg2.connect(host="localhost", port=port, user="postgres", dbname="postgres")
        connection.autocommit = True
        with connection.cursor() as cursor:
            cursor.execute(f"CREATE DATABASE {name}")
        connection.close()
        yield f"postgresql+psycopg2://postgres@localhost:{port}/{name}"
    finally:
        if started:
            _run([*as_user, pg_ctl, "-D", data, "-m", "fast", "-w", "-t", str(SERVER_TIMEOUT), "stop"])
        shutil.rmtree(folder, ignore_errors=True)
