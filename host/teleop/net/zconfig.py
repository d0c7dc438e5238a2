"""Zenoh session configurations of the robot endpoint and the operator station.

Always explicit: a side listens on or connects to the endpoints it is given, multicast
scouting is off (nothing is ever announced to or looked for on a network the user did not
name), and the default endpoint is loopback. Off loopback, a robot endpoint asks for
user/password authentication and access control on its command keys (docs/teleop-network.md).
"""

from __future__ import annotations

import json
import re
from dataclasses import dataclass, field

from cinegen.errors import CinegenError

DEFAULT_ENDPOINT = "tcp/127.0.0.1:7447"
# s: a controlling operator silent this long loses control and another may take it (the
# robot held after its 50 ms silence timeout long before); who may command at all is Access
DEFAULT_CONTROL_LEASE = 1.0
_ENDPOINT = re.compile(r"^(tcp|udp|tls|quic)/(\[[0-9a-fA-F:.]+\]|[A-Za-z0-9_.-]+):(\d{1,5})$")


class NetConfigError(CinegenError):
    """A bad endpoint, credential or access setting."""


def check_endpoint(endpoint: str) -> str:
    """A Zenoh locator such as tcp/127.0.0.1:7447, or a one-line error."""
    m = _ENDPOINT.match(endpoint or "")
    if m is None or not 0 < int(m[3]) < 65536:
        raise NetConfigError(f"{endpoint!r} is not a Zenoh endpoint: write PROTOCOL/HOST:PORT, "
                             f"e.g. {DEFAULT_ENDPOINT}")
    return endpoint


def zenoh_reason(exc: Exception) -> str:
    """Zenoh's error text without its source locations ("... at /path/file.rs:61.")."""
    return re.sub(r"\s+at \S+\.rs:\d+\.?", "", str(exc)).strip()


def is_loopback(endpoint: str) -> bool:
    host = _ENDPOINT.match(endpoint)[2].strip("[]")
    return host == "localhost" or host.startswith("127.") or host == "::1"


@dataclass
class Access:
    """Who may do what on one robot's keys: user -> password, and the users allowed to
    command (`operators`) or only to watch the state (`viewers`). Everything else,
    including every put on a command key by anyone not an operator, is denied."""

    users: dict[str, str] = field(default_factory=dict)
    operators: tuple[str, ...] = ()
    viewers: tuple[str, ...] = ()

    def dictionary(self) -> str:
        """The text of Zenoh's usrpwd dictionary file: one `user:password` a line."""
        for name, pw in self.users.items():
            if not name or ":" in name or "\n" in name or "\n" in pw or not pw:
                raise NetConfigError(f"user {name!r}: names have no ':' or newline, passwords are not empty")
        return "".join(f"{u}:{p}\n" for u, p in self.users.items())

    def acl(self, base_key: str) -> dict:
        """Zenoh 1.x access_control of the robot endpoint's session for the keys under
        `base_key` (cinegen/v1/<robot>): default deny; operators put commands and receive
        the state, viewers receive the state."""
        state, cmd = f"{base_key}/state/**", f"{base_key}/cmd/**"
        all_msgs = ["put", "delete", "declare_subscriber", "query", "reply", "declare_queryable",
                    "liveliness_token", "declare_liveliness_subscriber", "liveliness_query"]
        rules = [
            {"id": "command", "permission": "allow", "flows": ["ingress"], "messages": ["put"], "key_exprs": [cmd]},
            {"id": "command-interest", "permission": "allow", "flows": ["egress"],
             "messages": ["declare_subscriber"], "key_exprs": [cmd]},
            {"id": "watch", "permission": "allow", "flows": ["egress"], "messages": ["put"], "key_exprs": [state]},
            {"id": "watch-interest", "permission": "allow", "flows": ["ingress"],
             "messages": ["declare_subscriber"], "key_exprs": [state]},
        ]
        del all_msgs
        subjects, policies = [], []
        if self.operators:
            subjects.append({"id": "operators", "usernames": list(self.operators)})
            policies.append({"rules": ["command", "command-interest", "watch", "watch-interest"], "subjects": ["operators"]})
        if self.viewers:
            subjects.append({"id": "viewers", "usernames": list(self.viewers)})
            policies.append({"rules": ["watch", "watch-interest"], "subjects": ["viewers"]})
        return {"enabled": True, "default_permission": "deny", "rules": rules, "subjects": subjects, "policies": policies}


@dataclass(frozen=True)
class Tls:
    """The certificate files of a `tls/` endpoint (PEM). The robot endpoint listens with
    `cert` + `key`, and with `ca` asks every peer for a certificate that CA signed (mutual
    TLS); an operator or viewer connects with `ca` (the CA that signed the robot's
    certificate), and with `cert` + `key` when the robot asks for one."""

    ca: str | None = None
    cert: str | None = None
    key: str | None = None

    @classmethod
    def from_args(cls, args, endpoints, listening: bool) -> "Tls | None":
        """From --tls-ca/--tls-cert/--tls-key, checked against the endpoints (one line each)."""
        tls = cls(getattr(args, "tls_ca", None), getattr(args, "tls_cert", None), getattr(args, "tls_key", None))
        uses_tls = any(check_endpoint(e).startswith("tls/") for e in endpoints)
        given = [f for f in (tls.ca, tls.cert, tls.key) if f]
        if not uses_tls:
            if given:
                raise NetConfigError("--tls-ca, --tls-cert and --tls-key go with a tls/ endpoint")
            return None
        if (tls.cert is None) != (tls.key is None):
            raise NetConfigError("--tls-cert and --tls-key go together")
        if listening and tls.cert is None:
            raise NetConfigError("a tls/ endpoint listens with a certificate: give --tls-cert FILE and --tls-key FILE")
        if not listening and tls.ca is None:
            raise NetConfigError("a tls/ endpoint is checked against its CA: give --tls-ca FILE (the CA that signed "
                                 "the robot's certificate)")
        for f in given:
            try:
                with open(f, "rb"):
                    pass
            except OSError as exc:
                raise NetConfigError(f"{f}: cannot read the certificate file: {exc.strerror}") from None
        return tls

    def config(self, listening: bool) -> dict:
        """Zenoh 1.x's transport/link/tls settings."""
        out = {}
        if self.ca:
            out["root_ca_certificate"] = self.ca
        if listening:
            out.update(listen_certificate=self.cert, listen_private_key=self.key, enable_mtls=self.ca is not None)
        elif self.cert:  # Zenoh sends a connecting side's certificate only with mTLS on its side too
            out.update(connect_certificate=self.cert, connect_private_key=self.key, enable_mtls=True)
        return out


def add_tls_arguments(parser, listening: bool) -> None:
    """--tls-ca/--tls-cert/--tls-key for a command with a tls/ endpoint."""
    if listening:
        parser.add_argument("--tls-cert", help="with a tls/ endpoint: this robot's certificate (PEM)")
        parser.add_argument("--tls-key", help="with a tls/ endpoint: its private key (PEM)")
        parser.add_argument("--tls-ca", help="with a tls/ endpoint: accept only peers with a certificate this CA "
                                             "signed (mutual TLS)")
    else:
        parser.add_argument("--tls-ca", help="with a tls/ endpoint: the CA that signed the robot's certificate (PEM)")
        parser.add_argument("--tls-cert", help="with a tls/ endpoint whose robot asks for one: this side's "
                                               "certificate (PEM)")
        parser.add_argument("--tls-key", help="with --tls-cert: its private key (PEM)")


def session_config(*, listen=(), connect=(), user: str | None = None, password: str | None = None,
                   dictionary_file: str | None = None, acl: dict | None = None, mode: str = "peer",
                   tls: Tls | None = None):
    """A zenoh.Config with explicit endpoints and no multicast scouting."""
    import zenoh

    conf = zenoh.Config()
    conf.insert_json5("mode", json.dumps(mode))
    conf.insert_json5("listen/endpoints", json.dumps([check_endpoint(e) for e in listen]))
    conf.insert_json5("connect/endpoints", json.dumps([check_endpoint(e) for e in connect]))
    conf.insert_json5("scouting/multicast/enabled", "false")
    conf.insert_json5("scouting/gossip/enabled", "false")
    # a peer keeps retrying its connect endpoints: the robot may start after the operator
    conf.insert_json5("connect/timeout_ms", "-1")
    conf.insert_json5("connect/exit_on_failure", "false")
    auth = {}
    if user is not None:
        auth["user"], auth["password"] = user, password or ""
    if dictionary_file is not None:
        auth["dictionary_file"] = dictionary_file
    if auth:
        conf.insert_json5("transport/auth/usrpwd", json.dumps(auth))
    if acl is not None:
        conf.insert_json5("access_control", json.dumps(acl))
    if tls is not None:
        for key, value in tls.config(listening=bool(listen)).items():
            conf.insert_json5(f"transport/link/tls/{key}", json.dumps(value))
    return conf


def open_session(endpoint: str, user: str | None = None, password_file: str | None = None, tls: Tls | None = None):
    """A Zenoh session connected to a robot endpoint, for an operator (`cinegen teleop
    --robot-endpoint`) or a viewer (`cinegen ui --follow`): `password_file`'s first line is
    the password (never on a command line). Bad settings are one line each."""
    import zenoh

    endpoint = check_endpoint(endpoint)
    password = None
    if password_file:
        try:
            with open(password_file) as fh:
                password = fh.readline().rstrip("\n")
        except OSError as exc:
            raise NetConfigError(f"{password_file}: cannot read the password file: {exc.strerror}") from None
    if (user is None) != (password is None):
        raise NetConfigError("--user and --password-file go together")
    try:
        return zenoh.open(session_config(connect=[endpoint], user=user, password=password, tls=tls))
    except zenoh.ZError as exc:
        raise NetConfigError(f"cannot open a Zenoh session to {endpoint}: {zenoh_reason(exc)}") from None
