"""genericClient's messages, read, acted on and answered in one compiled loop.

The protocol and the ``OneActuator`` setup are those of :mod:`hybridlab.net.site_server`.
Once the size header is read, :func:`serve_messages` holds the connection: it receives
into one buffer every message that has come, acts on each (action code first: a trial
applied to the virtual lab from the committed state, a commit, a request answered), and
sends every answer as one ``send`` of a message preallocated for its action — the C
library's ``recv``, ``send`` and ``setsockopt`` called from compiled code, so that a
message costs its system calls and almost nothing else (the interpreter, cache-cold after
every switch to the element and back, took about as long again as the calls).

It returns to Python only for what Python must do (a code of :data:`REASONS` or one of
:data:`ENDED`, :data:`WAITING`, :data:`TRIAL`, :data:`SHORT_SEND`, :data:`FAILED`): a
receive that timed out (the socket's ``SO_RCVTIMEO``, so that the caller can look at its
stop flag and its timeout), a trial of a remote lab (a Python exchange over the network),
an answer the socket did not take at once, a message that ends the connection, the end of
the stream. ``stop[0] = 1`` makes it return :data:`STOPPED` before its next receive or
send.

The answers (``u = a x / aᵀa`` for a displacement or velocity ``x``, ``q = a f`` for a
force, ``k_t a aᵀ`` column by column for a stiffness, ``a = [1]`` or ``[−1, 1]``) are
computed when first asked after a trial or a commit and sent as they are until the next
one; getDamp and getMass are zeros for good; the initial stiffness is computed each time
it is asked (once per element). Numbers are the host's ``float64`` (little-endian on every
machine OpenSees runs on).
"""

from __future__ import annotations

import socket
import threading
from collections.abc import Callable
from typing import Any, Protocol

import numpy as np
from llvmlite import ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from hybridlab.plants.virtual_lab import lab_exchange

(OPEN, SETUP, SET_TRIAL, EXECUTE, COMMIT, GET_DAQ, GET_DISP, GET_VEL, GET_ACCEL, GET_FORCE,
 GET_TIME, GET_INITIAL_STIFF, GET_TANGENT_STIFF, GET_DAMP, GET_MASS) = range(1, 16)  # fmt: skip
SHUTDOWN, DIE = 98, 99
N_KINDS = GET_MASS + 1
"""Rows of the answers' table (one per action code up to getMass)."""
ZERO_ANSWERS = np.array([kind in (GET_DAMP, GET_MASS) for kind in range(N_KINDS)], np.uint8)
"""1 for the requests answered with zeros whatever the trial (getDamp, getMass)."""

ENDED, WAITING, TRIAL, SHORT_SEND, FAILED = range(5)
"""Returns of :func:`serve_messages` that do not end the connection early: the stream
ended between two messages or the element said 98/99; a receive timed out; a remote
trial to apply (``state[D]``, ``state[TIME]``); an answer not sent whole
(``cursor[KIND]``, ``cursor[SENT]`` bytes of it sent); a system call failed
(``cursor[ERRNO]``)."""
TRUNCATED, UNKNOWN_ACTION, NON_FINITE, OUT_OF_RANGE, NON_FINITE_REPLY, STOPPED = range(5, 11)
REASONS = {
    TRUNCATED: "truncated",
    UNKNOWN_ACTION: "unknown_action",
    NON_FINITE: "non_finite",
    OUT_OF_RANGE: "out_of_range",
    NON_FINITE_REPLY: "non_finite_reply",
    STOPPED: "stopped",
}
"""The returns that end the connection, by the reason the server counts."""

START, END, PROGRESS, KIND, SENT, ERRNO = range(6)
"""``cursor``: the unread bytes of the buffer, ``wire[START:END]``; 1 when a byte came
during the call; the answer not sent whole and the bytes of it sent; the ``errno`` of a
failed call."""
SIZE, N, I_TIME, HAS_TIME, DAQ = range(5)
REMOTE, QUICK_ACK, I_DISP, I_VEL, I_FORCE = range(DAQ + 5, DAQ + 10)
SHAPE_SIZE = I_FORCE + 1
"""``shape``: bytes per message; ``n`` basic DOFs; where the trial's time is and whether
it is sent; the five sizes of getDaq (``DAQ … DAQ + 4``); 1 for a remote lab; the
``TCP_QUICKACK`` option (0: none); the lab's channels read back."""
D, TIME, STEP, STROKE, STIFFNESS = range(5)
"""``state``: the trial's ``d = aᵀu`` (m) and time (s), the steps committed; the stroke
(m) and, for a remote lab, the tangent (N/m)."""
MESSAGES, COMMITS = range(2)
"""``counts``: messages read, commits."""

READ_AHEAD = 8
"""Messages one receive may take at once (the element writes unanswered ones ahead)."""
QUICK_ACK_OPTION = getattr(socket, "TCP_QUICKACK", 0)
"""Linux: acknowledge at once (0: no such option). The element writes an unanswered
message (setTrialResponse, commitState) and then a request; if its socket delays small
writes (Nagle) until the first one is acknowledged, a delayed acknowledgement here would
hold every step for tens of milliseconds. Setting the option sends an acknowledgement that
is due at once, so the site sets it after each unanswered message (an answer carries its
own acknowledgement)."""

_EINTR, _EAGAIN = 4, 11
"""Linux ``errno``: a call interrupted by a signal (retried); a timeout (``EWOULDBLOCK``)."""
_MSG_NOSIGNAL = 0x4000
"""``send`` flag: a closed peer is an ``EPIPE``, never a ``SIGPIPE``."""
_IPPROTO_TCP = 6

Codegen = Callable[[Any, ir.IRBuilder, Any, Any], ir.Value]
"""An intrinsic's code generator: context, builder, signature, arguments → the value."""
_I32 = ir.IntType(32)
_I64 = ir.IntType(64)
_BYTES = ir.IntType(8).as_pointer()


@intrinsic
def _recv(typingctx: Any, fd: Any, address: Any, length: Any) -> tuple[Any, Codegen]:
    """``recv(fd, address, length, 0)``: the C library's, on the bytes at ``address``."""
    sig = types.int64(types.int64, types.uintp, types.int64)

    def codegen(context: Any, builder: ir.IRBuilder, signature: Any, args: Any) -> ir.Value:
        fnty = ir.FunctionType(_I64, [_I32, _BYTES, _I64, _I32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "recv")
        sock, where, n = args
        return builder.call(
            fn, [builder.trunc(sock, _I32), builder.inttoptr(where, _BYTES), n, _I32(0)]
        )

    return sig, codegen


@intrinsic
def _send(typingctx: Any, fd: Any, address: Any, length: Any) -> tuple[Any, Codegen]:
    """``send(fd, address, length, MSG_NOSIGNAL)``: the C library's."""
    sig = types.int64(types.int64, types.uintp, types.int64)

    def codegen(context: Any, builder: ir.IRBuilder, signature: Any, args: Any) -> ir.Value:
        fnty = ir.FunctionType(_I64, [_I32, _BYTES, _I64, _I32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "send")
        sock, where, n = args
        flags = _I32(_MSG_NOSIGNAL)
        return builder.call(
            fn, [builder.trunc(sock, _I32), builder.inttoptr(where, _BYTES), n, flags]
        )

    return sig, codegen


@intrinsic
def _set_tcp_option(typingctx: Any, fd: Any, option: Any) -> tuple[Any, Codegen]:
    """``setsockopt(fd, IPPROTO_TCP, option, &1, 4)``: a TCP option switched on."""
    sig = types.int64(types.int64, types.int64)

    def codegen(context: Any, builder: ir.IRBuilder, signature: Any, args: Any) -> ir.Value:
        fnty = ir.FunctionType(_I32, [_I32, _I32, _I32, _BYTES, _I32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "setsockopt")
        sock, name = args
        one = cgutils.alloca_once_value(builder, _I32(1))
        got = builder.call(
            fn,
            [
                builder.trunc(sock, _I32),
                _I32(_IPPROTO_TCP),
                builder.trunc(name, _I32),
                builder.bitcast(one, _BYTES),
                _I32(4),
            ],
        )
        return builder.sext(got, _I64)

    return sig, codegen


@intrinsic
def _errno(typingctx: Any) -> tuple[Any, Codegen]:
    """The calling thread's ``errno`` (glibc's ``__errno_location``)."""
    sig = types.int64()

    def codegen(context: Any, builder: ir.IRBuilder, signature: Any, args: Any) -> ir.Value:
        fn = cgutils.get_or_insert_function(
            builder.module, ir.FunctionType(_I32.as_pointer(), []), "__errno_location"
        )
        return builder.sext(builder.load(builder.call(fn, [])), _I64)

    return sig, codegen


@njit(cache=True)
def _action(code: float) -> int:
    """The action of a message's first number; 0 when the protocol has no such action."""
    if not (1.0 <= code <= 99.0):  # NaN too
        return 0
    kind = int(code)
    if kind != code or (GET_MASS < kind < SHUTDOWN):
        return 0
    return kind


@njit(cache=True)
def site_tangent(
    k: int, p: np.ndarray, base: np.ndarray, scratch: np.ndarray, command: np.ndarray,
    d: float, measured: np.ndarray, truth: np.ndarray, i_force: int,
) -> float:  # fmt: skip
    """``k_t = (f(d + h) − f(d − h)) / 2h`` (N/m), ``h = 1e-6 · max(|d|, 1 mm)``: the
    measured force ``measured[i_force]`` one tick ``k`` of the lab from ``base`` with the
    actuator at ``d ± h`` (m)."""
    h = 1e-6 * max(abs(d), 1e-3)
    scratch[:] = base
    command[0] = d + h
    lab_exchange(k, p, scratch, command, measured, truth)
    up = measured[i_force]
    scratch[:] = base
    command[0] = d - h
    lab_exchange(k, p, scratch, command, measured, truth)
    return (up - measured[i_force]) / (2.0 * h)


@njit(cache=True)
def _pack(out: np.ndarray, at: int, x: float, n: int, kind: int) -> int:
    """``x`` for ``n`` DOFs into ``out[at:]`` (``u = a x / aᵀa`` for a displacement or
    velocity, ``q = a f`` for a force); the next free place."""
    if n == 1:
        out[at] = x
        return at + 1
    scale = 0.5 if kind != GET_FORCE else 1.0
    out[at] = -scale * x
    out[at + 1] = scale * x
    return at + 2


@njit(cache=True)
def _answer(
    kind: int, out: np.ndarray, shape: np.ndarray, state: np.ndarray, sample: np.ndarray,
    p: np.ndarray, base: np.ndarray, scratch: np.ndarray, command: np.ndarray,
    measured: np.ndarray, truth: np.ndarray,
) -> bool:  # fmt: skip
    """The values that answer request ``kind`` (6–13) into ``out`` (module docstring);
    whether they are all finite. ``base`` is the lab the tangent starts from."""
    n = shape[N]
    if kind == GET_DAQ:
        at = 0
        for j in range(5):
            if shape[DAQ + j] == 0:
                continue
            part = GET_DISP + j
            if part == GET_ACCEL:
                for i in range(n):
                    out[at + i] = 0.0
                at += n
            elif part == GET_TIME:
                out[at] = state[TIME]
                at += 1
            else:
                channel = shape[I_DISP] if part == GET_DISP else shape[I_VEL]
                if part == GET_FORCE:
                    channel = shape[I_FORCE]
                at = _pack(out, at, sample[channel], n, part)
        values = out[:at]
    elif kind == GET_DISP or kind == GET_VEL or kind == GET_FORCE:
        channel = shape[I_DISP] if kind == GET_DISP else shape[I_VEL]
        if kind == GET_FORCE:
            channel = shape[I_FORCE]
        values = out[: _pack(out, 0, sample[channel], n, kind)]
    elif kind == GET_ACCEL:
        values = out[:n]
        values[:] = 0.0
    elif kind == GET_TIME:
        values = out[:1]
        values[0] = state[TIME]
    else:  # a stiffness
        if shape[REMOTE]:
            k = state[STIFFNESS]
        else:
            d = 0.0 if kind == GET_INITIAL_STIFF else state[D]
            k = site_tangent(
                int(state[STEP]), p, base, scratch, command, d, measured, truth, shape[I_FORCE]
            )
        if n == 1:
            values = out[:1]
            values[0] = k
        else:
            values = out[:4]
            values[0], values[1], values[2], values[3] = k, -k, -k, k
    for x in values:
        if not np.isfinite(x):
            return False
    return True


@njit(cache=True, nogil=True)
def serve_messages(
    fd: int, wire: np.ndarray, floats: np.ndarray, cursor: np.ndarray, shape: np.ndarray,
    state: np.ndarray, p: np.ndarray, committed: np.ndarray, at_rest: np.ndarray,
    trial: np.ndarray, scratch: np.ndarray, command: np.ndarray, sample: np.ndarray,
    measured: np.ndarray, truth: np.ndarray, replies: np.ndarray, fresh: np.ndarray,
    stop: np.ndarray, counts: np.ndarray,
) -> int:  # fmt: skip
    """Serve the connection ``fd`` until Python must act (module docstring); the code.
    It runs without the interpreter's lock: the server's other threads go on meanwhile
    (its accept loop tells a second element the site is busy, its signal handler sets
    ``stop``).

    ``wire`` is the receive buffer (bytes; ``floats`` the same memory as ``float64``),
    ``replies`` the preallocated answers, one row of ``dataSize`` numbers per action, and
    ``fresh[kind]`` 1 while ``replies[kind]`` answers the trial. A virtual lab's trial is
    one tick ``k = state[STEP]`` from ``committed`` into ``trial`` with the actuator at
    ``d``, its measurement into ``sample``; a commit keeps ``trial`` as ``committed``.
    """
    size = shape[SIZE]
    n = shape[N]
    start, end = cursor[START], cursor[END]
    cursor[PROGRESS] = 0
    base = wire.ctypes.data
    answers = replies.ctypes.data
    while True:
        if end - start < size:  # read on: at least the rest of a message, all there is
            left = end - start
            for i in range(left):  # forward: the rest moves to the front
                wire[i] = wire[start + i]
            start, end = 0, left
            cursor[START], cursor[END] = start, end
            if stop[0]:
                return STOPPED
            got = _recv(fd, base + end, wire.size - end)
            if got > 0:
                end += got
                cursor[END] = end
                cursor[PROGRESS] = 1
                continue
            if got == 0:
                return TRUNCATED if end > 0 else ENDED
            err = _errno()
            if err == _EINTR:
                continue
            if err == _EAGAIN:
                return WAITING
            cursor[ERRNO] = err
            return FAILED
        m = start // 8
        start += size
        cursor[START] = start
        counts[MESSAGES] += 1
        kind = _action(floats[m])
        if kind == 0:
            return UNKNOWN_ACTION
        if kind <= COMMIT and shape[QUICK_ACK]:  # an unanswered message: acknowledge it
            _set_tcp_option(fd, shape[QUICK_ACK])
        if kind == SET_TRIAL:
            u0 = floats[m + 1]
            d = u0 if n == 1 else floats[m + 2] - u0
            t = floats[m + shape[I_TIME]] if shape[HAS_TIME] else state[TIME]
            if not (np.isfinite(u0) and np.isfinite(d) and np.isfinite(t)):  # u2 too, via d
                return NON_FINITE
            if abs(d) > state[STROKE]:
                return OUT_OF_RANGE
            fresh[:] = ZERO_ANSWERS
            state[D], state[TIME] = d, t
            if shape[REMOTE]:
                return TRIAL
            trial[:] = committed
            command[0] = d
            lab_exchange(int(state[STEP]), p, trial, command, sample, truth)
            continue
        if kind == COMMIT:
            if not shape[REMOTE]:
                committed[:] = trial
            state[STEP] += 1.0
            counts[COMMITS] += 1
            fresh[:] = ZERO_ANSWERS
            continue
        if kind <= COMMIT:  # open, setup, execute
            continue
        if kind >= SHUTDOWN:
            return ENDED
        if not fresh[kind]:
            tangent_base = at_rest if kind == GET_INITIAL_STIFF else committed
            if not _answer(
                kind, replies[kind], shape, state, sample, p, tangent_base, scratch,
                command, measured, truth,
            ):  # fmt: skip
                return NON_FINITE_REPLY
            fresh[kind] = kind != GET_INITIAL_STIFF  # the initial one is asked once
        if stop[0]:
            return STOPPED
        sent = _send(fd, answers + kind * size, size)
        while sent < 0 and _errno() == _EINTR:
            sent = _send(fd, answers + kind * size, size)
        if sent == size:
            continue
        if sent < 0:
            err = _errno()
            if err != _EAGAIN:
                cursor[ERRNO] = err
                return FAILED
            sent = 0
        cursor[KIND], cursor[SENT] = kind, sent
        return SHORT_SEND


class ServedSite(Protocol):
    """What the loop needs of a site (:class:`~hybridlab.net.site_server.Site`,
    :class:`~hybridlab.net.site_server.RemoteSite`)."""

    remote: bool
    i_disp: int
    i_vel: int
    i_force: int
    state: np.ndarray
    sample: np.ndarray
    measured: np.ndarray
    truth: np.ndarray

    @property
    def lab_arrays(self) -> tuple[np.ndarray, ...]:
        """``p, committed, at_rest, trial, scratch, command`` of :func:`serve_messages`."""
        ...


class StopFlag(threading.Event):
    """An event the compiled loop sees too: ``flag[0]`` is 1 once it is set."""

    def __init__(self) -> None:
        super().__init__()
        self.flag = np.zeros(1, dtype=np.uint8)

    def set(self) -> None:
        """Set the event and the flag."""
        self.flag[0] = 1
        super().set()


class Wire:
    """The buffers of one element's connection, served by :func:`serve_messages`.

    Parameters
    ----------
    site
        The site served.
    ctrl, daq
        The sizes of the element's control vectors and of the data it wants back (its
        size header).
    data_size
        ``float64`` per message.
    """

    def __init__(
        self, site: ServedSite, ctrl: tuple[int, ...], daq: tuple[int, ...], data_size: int
    ) -> None:
        self.site = site
        size = 8 * data_size
        self.wire = np.zeros(READ_AHEAD * size, dtype=np.uint8)
        self.floats = self.wire.view(np.float64)
        self.cursor = np.zeros(ERRNO + 1, dtype=np.int64)
        shape = np.zeros(SHAPE_SIZE, dtype=np.int64)
        shape[SIZE], shape[N] = size, ctrl[0]
        shape[I_TIME], shape[HAS_TIME] = 1 + sum(ctrl[:3]), ctrl[4]
        shape[DAQ : DAQ + 5] = daq
        shape[REMOTE], shape[QUICK_ACK] = site.remote, QUICK_ACK_OPTION
        shape[I_DISP], shape[I_VEL], shape[I_FORCE] = site.i_disp, site.i_vel, site.i_force
        self.shape = shape
        self.replies = np.zeros((N_KINDS, data_size))  # values first, zeros after
        self.fresh = ZERO_ANSWERS.copy()
        self.counts = np.zeros(COMMITS + 1, dtype=np.int64)

    def serve(self, fd: int, stop: StopFlag) -> int:
        """Serve connection ``fd`` until Python must act; the code of
        :func:`serve_messages`."""
        site = self.site
        p, committed, at_rest, trial, scratch, command = site.lab_arrays
        code = serve_messages(
            fd, self.wire, self.floats, self.cursor, self.shape, site.state, p, committed,
            at_rest, trial, scratch, command, site.sample, site.measured, site.truth,
            self.replies, self.fresh, stop.flag, self.counts,
        )  # fmt: skip
        return int(code)

    @property
    def progressed(self) -> bool:
        """Whether a byte came during the last :meth:`serve`."""
        return bool(self.cursor[PROGRESS])

    @property
    def unsent(self) -> memoryview:
        """The rest of the answer the socket did not take whole (after :data:`SHORT_SEND`)."""
        kind, sent = int(self.cursor[KIND]), int(self.cursor[SENT])
        return memoryview(self.replies[kind]).cast("B")[sent:]

    @property
    def errno(self) -> int:
        """The ``errno`` of the failed call (after :data:`FAILED`)."""
        return int(self.cursor[ERRNO])

    @property
    def messages(self) -> int:
        """Messages read."""
        return int(self.counts[MESSAGES])

    @property
    def commits(self) -> int:
        """Commits served."""
        return int(self.counts[COMMITS])
