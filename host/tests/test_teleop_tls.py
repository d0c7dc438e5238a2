"""A robot endpoint on a tls/ endpoint (loopback): an operator that trusts the CA which
signed the robot's certificate gets its state; one that trusts another CA, or speaks
plain tcp/ to it, gets nothing; with --tls-ca on the robot (mutual TLS) only a peer with a
certificate of that CA is admitted. The CLIs' TLS settings are one line each when wrong.
Certificates are made per test with the openssl command."""

from __future__ import annotations

import shutil
import socket
import subprocess

import numpy as np
import pytest

from cinegen.teleop.net.server import RobotDriver, RobotServer
from cinegen.teleop.net.zconfig import NetConfigError, Tls
from cinegen.teleop.robot_side import RobotState

pytestmark = pytest.mark.skipif(shutil.which("openssl") is None, reason="the openssl command is not installed")


def _openssl(*args, cwd):
    subprocess.run(["openssl", *args], cwd=cwd, check=True, capture_output=True)


def _ca(d, name):
    _openssl("req", "-x509", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{name}.key", "-out", f"{name}.pem",
             "-days", "2", "-subj", f"/CN={name}", cwd=d)


def _signed(d, ca, name, san, usage):
    _openssl("req", "-newkey", "rsa:2048", "-nodes", "-keyout", f"{name}.key", "-out", f"{name}.csr",
             "-subj", f"/CN={name}", cwd=d)
    (d / f"{name}.ext").write_text(f"subjectAltName={san}\nextendedKeyUsage={usage}\n")
    _openssl("x509", "-req", "-in", f"{name}.csr", "-CA", f"{ca}.pem", "-CAkey", f"{ca}.key", "-CAcreateserial",
             "-out", f"{name}.pem", "-days", "2", "-extfile", f"{name}.ext", cwd=d)


@pytest.fixture(scope="module")
def certs(tmp_path_factory):
    d = tmp_path_factory.mktemp("tls")
    _ca(d, "lab-ca")
    _ca(d, "other-ca")
    _signed(d, "lab-ca", "robot", "IP:127.0.0.1,DNS:localhost", "serverAuth,clientAuth")
    _signed(d, "lab-ca", "alice", "DNS:alice", "clientAuth,serverAuth")
    return {k: str(d / f"{k}.pem") for k in ("lab-ca", "other-ca", "robot", "alice")} | {
        "robot.key": str(d / "robot.key"), "alice.key": str(d / "alice.key")}


class _Still(RobotDriver):
    def command(self, cmd):
        pass

    def hold(self, reason):
        pass

    def state(self):
        return RobotState(t=0.0, command_seq=0, q=np.zeros(2), tool=np.array([0, 0, 0, 0, 0, 0, 1.0]))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _robot(endpoint, tls):
    from cinegen.teleop.net.cli import open_endpoint_session

    session = open_endpoint_session(endpoint, tls=tls)
    return session, RobotServer(_Still(), session, "r", state_every=10).start()


def _sees_state(endpoint, tls, wait=3.0) -> bool:
    from cinegen.teleop.net.remote import RemoteRobot
    from cinegen.teleop.net.zconfig import open_session

    rr = RemoteRobot(open_session(endpoint, tls=tls), "r", nq=2, own_session=True)
    try:
        return rr.wait_for_state(wait, commands=False)
    finally:
        rr.close()


def test_an_operator_that_trusts_the_robots_ca_is_served_one_that_does_not_sees_nothing(certs):
    endpoint = f"tls/127.0.0.1:{_free_port()}"
    session, server = _robot(endpoint, Tls(cert=certs["robot"], key=certs["robot.key"]))
    try:
        assert _sees_state(endpoint, Tls(ca=certs["lab-ca"]), wait=15.0)
        assert not _sees_state(endpoint, Tls(ca=certs["other-ca"]))  # the robot's certificate is not from it
        assert not _sees_state(endpoint.replace("tls/", "tcp/"), None)  # plain tcp to a TLS listener
    finally:
        server.stop()
        session.close()


def test_with_a_ca_on_the_robot_only_a_peer_with_a_certificate_of_that_ca_is_admitted(certs):
    endpoint = f"tls/127.0.0.1:{_free_port()}"
    session, server = _robot(endpoint, Tls(ca=certs["lab-ca"], cert=certs["robot"], key=certs["robot.key"]))
    try:
        assert _sees_state(endpoint, Tls(ca=certs["lab-ca"], cert=certs["alice"], key=certs["alice.key"]), wait=15.0)
        assert not _sees_state(endpoint, Tls(ca=certs["lab-ca"]))  # no certificate of its own
    finally:
        server.stop()
        session.close()


@pytest.mark.parametrize("endpoint, given, listening, says", [
    ("tls/127.0.0.1:7447", {}, True, "listens with a certificate: give --tls-cert FILE and --tls-key FILE"),
    ("tls/127.0.0.1:7447", {}, False, "give --tls-ca FILE (the CA that signed the robot's certificate)"),
    ("tls/127.0.0.1:7447", {"tls_cert": "x.pem"}, True, "--tls-cert and --tls-key go together"),
    ("tcp/127.0.0.1:7447", {"tls_ca": "ca.pem"}, False, "go with a tls/ endpoint"),
    ("tls/127.0.0.1:7447", {"tls_ca": "/nonexistent/ca.pem"}, False, "cannot read the certificate file"),
])
def test_tls_settings_that_cannot_work_are_one_line_each(endpoint, given, listening, says):
    args = type("Args", (), {"tls_ca": None, "tls_cert": None, "tls_key": None, **given})()
    with pytest.raises(NetConfigError, match=says.replace("(", r"\(").replace(")", r"\)")):
        Tls.from_args(args, [endpoint], listening=listening)


def test_the_clis_refuse_a_tls_endpoint_without_its_files_in_one_line(capsys):
    from cinegen import raff
    from cinegen.cli import main

    robot_file = str(raff.example("industrial_6r"))
    for argv in (["robot", robot_file, "--zenoh", "tls/127.0.0.1:7447"],
                 ["teleop", robot_file, "--robot-endpoint", "tls/127.0.0.1:7447"],
                 ["ui", robot_file, "--follow", "tls/127.0.0.1:7447", "--no-watch"]):
        assert main(argv) == 1, argv
        err = capsys.readouterr().err
        assert "tls" in err and "Traceback" not in err and len(err.strip().splitlines()) == 1, err
