"""Who may join a sweep's Dask cluster, and how this process knows it reached the right one: Dask's own TLS.

A task's result comes back from a worker as a pickle, which this process loads: whoever can register a worker with
the scheduler runs code in ``naodyn sweep``. So

* the local cluster (:func:`local`) uses TLS with a certificate authority made for it alone
  (:meth:`distributed.Security.temporary`, in memory): its scheduler, nannies, workers and this client hold the only
  certificate it trusts, so a worker started by anyone else — a plain ``dask worker``, or one with other
  certificates — cannot join it;
* a ``tls://HOST:PORT`` scheduler (:func:`for_address`) is reached with the user's certificates: a SECURITY file
  (:func:`load`, ``naodyn sweep --security FILE``), or else Dask's configuration
  (``distributed.comm.tls.ca-file``, ``distributed.comm.tls.client.cert`` and ``.key``); without either it is
  refused;
* a ``tcp://HOST:PORT`` scheduler is allowed, with :data:`PLAIN_RISK` as a :class:`PlainScheduler` warning.

A SECURITY file is TOML, its paths relative to it::

    ca_file = "ca.pem"       # the authority that signed the scheduler's and the workers' certificates
    cert = "client.pem"      # this client's certificate, signed by it
    key = "client-key.pem"   # its private key (omit it when cert holds the key too)

Each file is read by :func:`naodyn.fileio.files.read_text` (bounded) and handed to Dask as its text.
"""

from __future__ import annotations

import ssl
import tomllib
import warnings
from pathlib import Path
from typing import Any

from naodyn.errors import InvalidSecurityFile, OutOfRange
from naodyn.fileio.files import read_text

#: The keys of a SECURITY file, and what each names.
KEYS = {
    "ca_file": "the certificate authority of the cluster",
    "cert": "this client's certificate",
    "key": "this client's private key",
}
#: The largest certificate or key file read (a PEM chain is a few kB).
MAX_PEM_BYTES = 1 << 20
#: What a ``tcp://`` scheduler means, in the warning of :func:`for_address` and ``naodyn sweep --help``.
PLAIN_RISK = (
    "tcp:// is neither encrypted nor authenticated: any process that can reach the scheduler can join it as a "
    "worker, run code in this process (a task's result is a pickle) and send rows of its choosing; use tls:// "
    "with --security FILE"
)
#: What the Dask dashboard means, in ``naodyn sweep --help`` and the warning of ``--dashboard`` off loopback.
DASHBOARD_RISK = (
    "the Dask dashboard has no authentication: anyone who can reach that address sees the cluster, its "
    "scheduler's address and its tasks"
)


class PlainScheduler(UserWarning):
    """A sweep sent to a ``tcp://`` scheduler (:data:`PLAIN_RISK`)."""


def local() -> Any:
    """The :class:`distributed.Security` of a local cluster: TLS with certificates made for it alone."""
    from distributed import Security

    return Security.temporary()


def _security(ca: str, cert: str, key: str | None) -> Any:
    from distributed import Security

    return Security(tls_ca_file=ca, tls_client_cert=cert, tls_client_key=key, require_encryption=True)


def load(path: str | Path) -> Any:
    """The :class:`distributed.Security` of a SECURITY file (module docstring); a file that cannot be read, is not
    TOML, has another key, or names a file that is not a PEM certificate or key raises
    :class:`~naodyn.errors.InvalidSecurityFile` naming it."""
    path = Path(path)
    text = read_text(path, InvalidSecurityFile, kind="SECURITY file (TOML)")
    try:
        table = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, RecursionError) as exc:
        raise InvalidSecurityFile(f"{path}: not valid TOML ({' '.join(str(exc).split())})") from exc
    for name in table:
        if name not in KEYS:
            raise InvalidSecurityFile(f"{path}: unknown key {name!r}; valid keys: {', '.join(KEYS)}")
    texts: dict[str, str | None] = {}
    for name, meaning in KEYS.items():
        value = table.get(name)
        if value is None and name == "key":
            texts[name] = None
            continue
        if not isinstance(value, str) or not value:
            raise InvalidSecurityFile(f"{path}: {name} = {value!r}; valid: the path of {meaning} (a PEM file)")
        try:
            pem = read_text(path.parent / value, InvalidSecurityFile, limit=MAX_PEM_BYTES, kind=f"PEM file ({meaning})")
        except InvalidSecurityFile as exc:
            raise InvalidSecurityFile(f"{path}: {name} = {value!r}: {exc}") from exc
        if "-----BEGIN " not in pem:
            raise InvalidSecurityFile(f"{path}: {name} = {value!r} is not a PEM file ({meaning})")
        texts[name] = pem
    security = _security(texts["ca_file"] or "", texts["cert"] or "", texts["key"])
    try:
        security.get_connection_args("client")  # the certificates load, and the key is the certificate's
    except (ssl.SSLError, ValueError) as exc:
        raise InvalidSecurityFile(f"{path}: its certificates do not load ({' '.join(str(exc).split())})") from exc
    return security


def for_address(address: str, security: Any = None) -> Any:
    """The :class:`distributed.Security` to reach the scheduler ``address`` (``tls://`` or ``tcp://``) with:
    ``security`` (from :func:`load`), or Dask's configuration. A ``tls://`` address without certificates raises
    :class:`~naodyn.errors.OutOfRange`; a ``tcp://`` one warns (:class:`PlainScheduler`)."""
    from distributed import Security

    found: Any = Security() if security is None else security
    if address.startswith("tls://"):
        if not (found.tls_ca_file and found.tls_client_cert):
            raise OutOfRange(
                "security",
                None,
                f"certificates for {address}: --security FILE (ca_file, cert, key), or Dask's configuration "
                "distributed.comm.tls.ca-file, distributed.comm.tls.client.cert and .key",
            )
    elif security is not None:
        raise OutOfRange("security", "a SECURITY file", f"omitted for {address} (certificates are for tls://)")
    else:
        warnings.warn(f"{address}: {PLAIN_RISK}", PlainScheduler, stacklevel=3)
    return found
