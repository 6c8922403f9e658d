"""Which dask clusters runs may go to, who chooses them, how they are reached, and the executor a choice
names: one per call for the command line, one per cluster for the whole process (the dashboard).

A dask client trusts its cluster: results come back as pickles, and unpickling runs code. So whoever picks
the scheduler address can run commands on the machine that connects. The rule that follows:

- **The command line** (`detf map --scheduler ...`) is run by this machine's own user, who may name any
  address; it is checked (`parse_address`) before any connection is tried.
- **The dashboard** connects only to the clusters its operator configured when starting the server
  (`configured`): `$DETF_SCHEDULER` (one address, or `local`), `$DETF_SCHEDULERS` (`name=address;...`), or
  `panel serve dashboard --args --scheduler name=address ...`. A page picks one of those names; it can never
  type an address.

    parse_address(text, flag)    -> "tcp://host:port" / "tls://host:port"; InputError naming what is wrong
    canonical(spec, flag)        -> "threads", "local" or a checked address
    configured(environ, argv)    -> {name shown to the user: canonical spec}, "this machine" first
    shared(spec)                 -> the process's one executor for `spec` (None for threads), made on first
                                    use: one LocalCluster at most, one Client per address; closed at exit
    executor_from(spec)          -> the CLI's executor, for the caller to close: None / "" / "threads" -> None
                                    (the caller's local default), "local" -> a LocalCluster of this machine's
                                    cores, "tcp://host:8786" -> that scheduler; spec None reads $DETF_SCHEDULER
    describe(executor)           -> where runs go, for the user
    connect(address, timeout)    -> a distributed.Client, or InputError within `timeout` seconds

Connecting is bounded for real: the scheduler must answer an `identity` request within `timeout` before a
Client is made (distributed's own Client(timeout=...) waited for ever on a listener that accepts and never
answers), and no process-wide lock is held meanwhile (one lock per address, so a second user of the same
address waits for the same connection, and users of other addresses do not wait at all).
"""
from __future__ import annotations

import asyncio
import atexit
import ipaddress
import logging
import os
import re
import threading

from engine.errors import InputError
from engine.parallel.executors import DaskExecutor, local_cluster

log = logging.getLogger(__name__)

ENV_VAR = "DETF_SCHEDULER"  # one address or 'local': the CLI's default, and a cluster the dashboard offers
ENV_LIST = "DETF_SCHEDULERS"  # 'name=address;name=address': more clusters the dashboard offers
CONNECT_TIMEOUT = 4.0  # s for a scheduler to accept and answer (a refusal takes ≤ 5 s in all, teardown included)
THIS_MACHINE = "this machine"
LOCAL_NAME = "dask cluster on this machine"
SCHEMES = ("tcp", "tls")  # inproc is in-process only; ucx needs its own stack and is not offered
MAX_QUOTE = 80  # characters of a typed address quoted back in a message

_HOST = re.compile(r"^(?=.{1,253}$)[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?"
                   r"(?:\.[A-Za-z0-9](?:[A-Za-z0-9-]{0,61}[A-Za-z0-9])?)*$")


def _quoted(text: str) -> str:
    text = str(text)
    return repr(text if len(text) <= MAX_QUOTE else text[:MAX_QUOTE] + "…")


def parse_address(text: str, flag: str = "--scheduler") -> str:
    """A scheduler address checked and written out: scheme tcp (the default) or tls, a host name or IP
    address, a port 1-65535. InputError (one line, quoting at most MAX_QUOTE characters) otherwise."""
    raw = str(text).strip()
    shown = _quoted(raw)
    scheme, sep, rest = raw.partition("://")
    if not sep:
        scheme, rest = "tcp", raw
    scheme = scheme.lower()
    if scheme not in SCHEMES:
        raise InputError(f"{flag} {shown}: scheme {scheme[:20]!r} is not supported; use tcp://HOST:PORT or "
                         "tls://HOST:PORT")
    if rest.startswith("["):  # [IPv6]:port
        host, close, port = rest[1:].partition("]")
        if not close or not port.startswith(":"):
            raise InputError(f"{flag} {shown}: expected [IPv6 address]:PORT")
        port = port[1:]
        try:
            ipaddress.IPv6Address(host)
        except ValueError:
            raise InputError(f"{flag} {shown}: {host[:60]!r} is not an IPv6 address") from None
        host = f"[{host}]"
    else:
        host, colon, port = rest.rpartition(":")
        if not colon:
            raise InputError(f"{flag} {shown}: no port; expected {scheme}://HOST:PORT (a dask scheduler "
                             "listens on 8786 by default)")
        if not _HOST.match(host):
            raise InputError(f"{flag} {shown}: {host[:60]!r} is not a host name or IP address")
    if not port.isdigit() or not 1 <= int(port) <= 65535:
        raise InputError(f"{flag} {shown}: port {port[:20]!r} is not a number from 1 to 65535")
    return f"{scheme}://{host}:{int(port)}"


def canonical(spec: str | None, flag: str = "--scheduler") -> str:
    """'threads' (this process's threads: '', 'threads', 'none'), 'local' (any case), or a checked address
    (a tls:// one with its certificates found, see `security_for`)."""
    s = (spec or "").strip()
    if s.lower() in ("", "threads", "none"):
        return "threads"
    if s.lower() == "local":
        return "local"
    address = parse_address(s, flag)
    security_for(address)
    return address


def security_for(address: str):
    """The distributed.Security for `address`: None for tcp; for tls, certificates from the dask config
    (distributed.comm.tls.ca-file, .client.cert, .client.key, e.g. $DASK_DISTRIBUTED__COMM__TLS__CA_FILE),
    refused by name when they are missing, since tls without a CA is no authentication at all."""
    if not address.startswith("tls://"):
        return None
    from distributed.security import Security

    try:
        security = Security(require_encryption=True)
        ssl_context = security.get_connection_args("client").get("ssl_context")
    except (OSError, ValueError) as exc:
        raise InputError(f"--scheduler {address}: the TLS certificates in the dask config cannot be read "
                         f"({type(exc).__name__}: {str(exc)[:120]})") from None
    if ssl_context is None or not security.tls_ca_file:
        raise InputError(f"--scheduler {address}: tls:// needs certificates: set distributed.comm.tls.ca-file, "
                         ".client.cert and .client.key in the dask config (or $DASK_DISTRIBUTED__COMM__TLS__CA_FILE, "
                         "..._CLIENT__CERT, ..._CLIENT__KEY)")
    return security


def probe(address: str, security=None, timeout: float = CONNECT_TIMEOUT) -> dict:
    """Ask the scheduler at `address` who it is, all within `timeout` seconds (connect, handshake, answer);
    InputError naming the address otherwise. The question is asked on an event loop of its own, in a thread
    of its own, so it works from any thread, one that runs an event loop included (asyncio.run refuses to
    start there: a server's loop thread, a notebook, a test suite that left a loop running)."""
    from distributed.core import rpc

    args = {} if security is None else security.get_connection_args("client")

    async def ask():
        r = rpc(address, connection_args=args, timeout=timeout)
        try:
            return await r.identity()
        finally:
            await r.close_rpc()

    answer: dict = {}

    def run():
        try:
            answer["info"] = asyncio.run(asyncio.wait_for(ask(), timeout))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread below
            answer["error"] = exc

    t = threading.Thread(target=run, daemon=True, name="detf-dask-probe")
    t.start()
    t.join(timeout + 1.0)  # wait_for ends the question at `timeout`; the second is the loop's teardown
    try:
        if "error" in answer:
            raise answer["error"]
        if "info" not in answer:
            raise TimeoutError
        info = answer["info"]
    except (asyncio.TimeoutError, TimeoutError):
        raise InputError(f"scheduler {address}: cannot reach a dask scheduler there within {timeout:g} s "
                         "(nothing answered)") from None
    except OSError as exc:
        raise InputError(f"scheduler {address}: cannot reach a dask scheduler there within {timeout:g} s "
                         f"({type(exc).__name__})") from None
    except Exception as exc:  # a peer that speaks something else: its bytes do not decode as dask messages
        raise InputError(f"scheduler {address}: what answered is not a dask scheduler "
                         f"({type(exc).__name__})") from None
    if not isinstance(info, dict) or info.get("type") != "Scheduler":
        raise InputError(f"scheduler {address}: what answered is not a dask scheduler")
    return info


def connect(address: str, timeout: float = CONNECT_TIMEOUT):
    """A distributed.Client for the scheduler at `address` (checked first); InputError within about
    `timeout` seconds if it is not a reachable dask scheduler."""
    address = parse_address(address)
    security = security_for(address)
    probe(address, security, timeout)
    from distributed import Client

    made: dict = {}

    def make():
        try:
            made["client"] = Client(address, timeout=timeout, set_as_default=False, security=security)
        except BaseException as exc:  # noqa: BLE001 - reported to the caller below
            made["error"] = exc

    # The scheduler answered; should it fall silent between the probe and the Client's own handshake, the
    # Client would wait for ever, so it is made in a thread of its own and given up on after `timeout`.
    t = threading.Thread(target=make, daemon=True, name="detf-dask-connect")
    t.start()
    t.join(timeout)
    if "client" in made:
        return made["client"]
    if t.is_alive():
        threading.Thread(target=_close_when_made, args=(t, made), daemon=True).start()
        raise InputError(f"scheduler {address}: the scheduler stopped answering while connecting "
                         f"(waited {timeout:g} s)")
    exc = made.get("error")
    raise InputError(f"scheduler {address}: cannot connect ({type(exc).__name__}: {str(exc)[:120]})")


def _close_when_made(thread: threading.Thread, made: dict) -> None:
    thread.join()
    if "client" in made:
        made["client"].close()


# --------------------------------------------------------------------------- what the dashboard may use
def configured(environ=None, argv=None) -> dict[str, str]:
    """The clusters the server's operator allows: {name shown in the page: canonical spec}, THIS_MACHINE
    first. From $DETF_SCHEDULER, $DETF_SCHEDULERS ('name=address;...') and `--scheduler name=address` (or
    `--scheduler address`) in `argv` (panel serve's --args). An entry that does not parse is left out and
    logged for the operator; the page never offers it."""
    environ = os.environ if environ is None else environ
    argv = [] if argv is None else list(argv)
    entries = []
    if environ.get(ENV_VAR, "").strip():
        entries.append(environ[ENV_VAR])
    entries += [e for e in environ.get(ENV_LIST, "").split(";") if e.strip()]
    for i, a in enumerate(argv):
        if a == "--scheduler" and i + 1 < len(argv):
            entries.append(argv[i + 1])
        elif a.startswith("--scheduler="):
            entries.append(a.split("=", 1)[1])
    out = {THIS_MACHINE: "threads"}
    for entry in entries:
        name, eq, spec = entry.partition("=")
        if not eq or "://" in name:  # a bare address (tcp://h:p has no '=' before its '://')
            name, spec = "", entry
        name, spec = name.strip(), spec.strip()
        try:
            spec = canonical(spec, "scheduler")
        except InputError as exc:
            log.error("configured scheduler left out: %s", exc)
            continue
        if spec == "threads":
            continue
        name = name or (LOCAL_NAME if spec == "local" else spec)
        if spec not in out.values():
            out[name] = spec
    return out


# --------------------------------------------------------------------------- one connection per cluster
_SHARED: dict = {}  # canonical spec -> executor
_SPEC_LOCKS: dict = {}  # canonical spec -> the lock its first connection is made under
_LOCK = threading.Lock()  # guards the two dicts only; never held while connecting


def shared(spec: str, timeout: float = CONNECT_TIMEOUT):
    """The process's executor for `spec` (None: this process's threads). 'local' starts one LocalCluster
    for the whole process at first use; an address gets one Client, made again if its connection was lost.
    InputError (within about `timeout` s) if the scheduler cannot be reached."""
    spec = canonical(spec)
    if spec == "threads":
        return None
    with _LOCK:
        lock = _SPEC_LOCKS.setdefault(spec, threading.Lock())
    with lock:
        ex = _SHARED.get(spec)
        if ex is not None and ex.client.status not in ("running", "connecting"):
            with _LOCK:
                _SHARED.pop(spec, None)
            ex.close()
            ex = None
        if ex is None:
            if spec == "local":
                cluster, client = local_cluster()
                ex = DaskExecutor(client, cluster=cluster)
            else:
                ex = DaskExecutor(connect(spec, timeout), own=True)  # its client is closed with the process
            with _LOCK:
                _SHARED[spec] = ex
        return ex


def close_shared() -> None:
    """Close every shared executor (at process exit: the LocalCluster's worker processes go with it)."""
    with _LOCK:
        items = list(_SHARED.values())
        _SHARED.clear()
    for ex in items:
        try:
            ex.close()
        except Exception:  # closing at exit: a cluster already gone is fine
            log.debug("closing an executor failed", exc_info=True)


atexit.register(close_shared)


# --------------------------------------------------------------------------- what the command line uses
def executor_from(spec: str | None = None, timeout: float = CONNECT_TIMEOUT):
    """The executor `spec` names, for the caller to close (see the module docstring); None means the
    caller's local default. A bad address is InputError naming it, before any connection is tried."""
    if spec is None:
        spec = os.environ.get(ENV_VAR, "")
    spec = canonical(spec)
    if spec == "threads":
        return None
    if spec == "local":
        cluster, client = local_cluster()
        return DaskExecutor(client, cluster=cluster)
    return DaskExecutor(connect(spec, timeout), own=True)


def describe(executor) -> str:
    """Where runs go, for the user."""
    return "this machine (threads)" if executor is None else executor.describe()
